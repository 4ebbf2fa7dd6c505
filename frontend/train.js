// Training page: start jobs, follow one live over server-sent events, list jobs and models.
import { $, el, option, row, say } from "/static/lib/dom.js";
import { getJSON, postJSON } from "/static/lib/http.js";
import { jobPanel } from "/static/lib/jobs.js";
import { mountNav } from "/static/lib/nav.js";

let curves = { autoencoder: [], train: [], val: [] };

function fmtTime(s) {
  if (s === null || s === undefined) return "–";
  return s > 90 ? `${Math.round(s / 60)} min` : `${Math.round(s)} s`;
}

function drawCurves() {
  const c = $("curves"), ctx = c.getContext("2d");
  ctx.clearRect(0, 0, c.width, c.height);
  const series = [[curves.autoencoder, "#b48cff"], [curves.train, "#4fc3f7"], [curves.val, "#ffb74d"]];
  const all = series.flatMap(([s]) => s.map((p) => p[1])).filter((v) => v > 0);
  if (!all.length) return;
  const lo = Math.log10(Math.min(...all)), hi = Math.log10(Math.max(...all)) + 1e-6;
  ctx.strokeStyle = "#333"; ctx.strokeRect(0.5, 0.5, c.width - 1, c.height - 1);
  ctx.fillStyle = "#888"; ctx.font = "11px sans-serif";
  ctx.fillText(`${Math.pow(10, hi).toPrecision(3)}`, 4, 12);
  ctx.fillText(`${Math.pow(10, lo).toPrecision(3)}`, 4, c.height - 4);
  for (const [pts, color] of series) {
    if (pts.length < 1) continue;
    const maxX = Math.max(...pts.map((p) => p[0]));
    ctx.strokeStyle = color; ctx.lineWidth = 2; ctx.beginPath();
    pts.forEach(([x, y], i) => {
      const px = 40 + (c.width - 50) * (x / Math.max(maxX, 1));
      const py = 10 + (c.height - 20) * (1 - (Math.log10(Math.max(y, 1e-12)) - lo) / (hi - lo));
      i ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
    });
    ctx.stroke();
  }
}

function jobStatus(job) {
  const phase = job.phase ? ` · ${job.phase}` : "";
  return `${job.status}${phase} · ${Math.round(100 * job.progress)}% · ${fmtTime(job.eta_s)} left${job.error ? " · " + job.error : ""}`;
}

function showResult(job) {
  if (job.status === "succeeded" && job.result) {
    const m = job.metrics || {};
    $("result").hidden = false;
    $("result").innerHTML = "";
    const lines = [`model ${job.result.model_id} (${job.result.controller})`,
      `validation MSE ${m.val_mse?.toFixed?.(1) ?? "–"} deg², command accuracy ${m.val_command_accuracy !== null && m.val_command_accuracy !== undefined ? (100 * m.val_command_accuracy).toFixed(1) + "%" : "–"}`,
      `training MSE ${m.train_mse?.toFixed?.(1)}, accuracy ${(100 * m.train_command_accuracy).toFixed(1)}%`,
      `${m.train_frames} training frames in ${m.train_episodes} episodes, ${m.val_frames} validation frames; ${m.train_seconds} s`,
      `labeler edits used: ${m.relabelled_frames ?? 0} frames relabelled, ${m.excluded_frames ?? 0} excluded`];
    for (const l of lines) $("result").appendChild(el("div", l));
    const b = el("button", "Drive with it"); b.onclick = () => drive(job.result.model_id);
    $("result").appendChild(b);
  } else {
    $("result").hidden = true;
  }
}

function onProgress(e) {
  if (e.epoch === undefined) return;
  if (e.phase === "autoencoder") curves.autoencoder.push([e.epoch, e.loss]);
  else { curves.train.push([e.epoch, e.loss]); if (e.val_loss !== undefined) curves.val.push([e.epoch, e.val_loss]); }
  drawCurves();
}

const panel = jobPanel({
  keep: (j) => j.kind !== "eval",
  title: (job) => `${job.id} · ${job.params.controller}`,
  status: jobStatus,
  cells: (j) => [j.id, j.params.controller, j.status, `${Math.round(100 * j.progress)}%`, j.result ? j.result.model_id : (j.error || ""), new Date(j.created_at).toLocaleString()],
  onJob: showResult,
  onEvent: onProgress,
  onStart: () => { curves = { autoencoder: [], train: [], val: [] }; drawCurves(); },
  onEnd: () => { panel.load(); loadModels(); },
});

async function drive(modelId) {
  try {
    await postJSON("/api/drive", { driver: `model:${modelId}` });
    location.href = "/";
  } catch (err) { say(err.message); }
}

function modelRow(m) {
  const mm = m.metrics || {};
  const acc = mm.val_command_accuracy;
  const tr = row([m.id, m.kind, mm.val_mse !== undefined && mm.val_mse !== null ? mm.val_mse.toFixed(1) : (mm.val_reconstruction_mse?.toFixed?.(3) ?? "–"), acc !== undefined && acc !== null ? `${(100 * acc).toFixed(1)}%` : "–", mm.train_frames ?? mm.frames ?? "–"]);
  const td = el("td");
  if (m.kind !== "autoencoder") {
    const b = el("button", "Drive"); b.onclick = () => drive(m.id); td.appendChild(b);
    const e = el("a", " Evaluate"); e.href = `/eval?model=${encodeURIComponent(m.id)}`; td.appendChild(e);
  }
  tr.appendChild(td);
  return tr;
}

async function loadModels() {
  const models = await getJSON("/api/models");
  $("models").innerHTML = "";
  $("ae-id").length = 1;
  for (const m of models) {
    if (m.kind === "autoencoder") $("ae-id").appendChild(option(m.id));
    $("models").appendChild(modelRow(m));
  }
}

function showKindHelp() {
  const chosen = $("controller").selectedOptions[0];
  $("controller-help").textContent = chosen ? chosen.title : "";
}

async function loadKinds() {
  const [kinds, defaults] = await Promise.all([getJSON("/api/kinds"), getJSON("/api/training/defaults")]);
  for (const k of kinds) { const o = option(k.kind, k.label); o.title = k.help; $("controller").appendChild(o); }
  $("controller").value = defaults.controller;
  showKindHelp();
  $("defaults").textContent = JSON.stringify(defaults, null, 2);
}

$("job-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const body = {
    controller: $("controller").value,
    episodes: $("episodes").value.trim() || null,
    autoencoder_episodes: $("ae-episodes").value.trim() || null,
    autoencoder_id: $("ae-id").value || null,
    seed: Number($("seed").value || 0),
    epochs: $("epochs").value ? Number($("epochs").value) : null,
    output_mode: $("mode").value,
  };
  try {
    const job = await postJSON("/api/jobs", body);
    say(`job ${job.id} started`);
    panel.follow(job.id);
    panel.load();
  } catch (err) { say(err.message); }
});
$("controller").addEventListener("change", showKindHelp);

mountNav();
loadKinds().catch((err) => say(err.message));
loadModels();
panel.load().then((jobs) => { if (jobs.length) panel.follow(jobs[0].id); });
