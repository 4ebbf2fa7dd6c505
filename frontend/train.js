// Training page: start jobs, follow one live over server-sent events, list jobs and models.
import { getJSON, postJSON } from "/static/http.js";

const $ = (id) => document.getElementById(id);
let source = null;
let curves = { autoencoder: [], train: [], val: [] };

function say(text) { $("message").textContent = text; }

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

function showJob(job) {
  $("job-title").textContent = `${job.id} · ${job.params.controller}`;
  $("bar").style.width = `${Math.round(100 * job.progress)}%`;
  const phase = job.phase ? ` · ${job.phase}` : "";
  $("job-status").textContent = `${job.status}${phase} · ${Math.round(100 * job.progress)}% · ${fmtTime(job.eta_s)} left${job.error ? " · " + job.error : ""}`;
  $("cancel").hidden = !["queued", "running"].includes(job.status);
  if (job.status === "succeeded" && job.result) {
    const m = job.metrics || {};
    $("result").hidden = false;
    $("result").innerHTML = "";
    const lines = [`model ${job.result.model_id} (${job.result.controller})`,
      `validation MSE ${m.val_mse?.toFixed?.(1) ?? "–"} deg², command accuracy ${m.val_command_accuracy !== null && m.val_command_accuracy !== undefined ? (100 * m.val_command_accuracy).toFixed(1) + "%" : "–"}`,
      `training MSE ${m.train_mse?.toFixed?.(1)}, accuracy ${(100 * m.train_command_accuracy).toFixed(1)}%`,
      `${m.train_frames} training frames in ${m.train_episodes} episodes, ${m.val_frames} validation frames; ${m.train_seconds} s`,
      `labeler edits used: ${m.relabelled_frames ?? 0} frames relabelled, ${m.excluded_frames ?? 0} excluded`];
    for (const l of lines) { const p = document.createElement("div"); p.textContent = l; $("result").appendChild(p); }
    const b = document.createElement("button"); b.textContent = "Drive with it"; b.onclick = () => drive(job.result.model_id);
    $("result").appendChild(b);
  } else {
    $("result").hidden = true;
  }
}

function follow(jobId) {
  if (source) source.close();
  curves = { autoencoder: [], train: [], val: [] };
  $("log").textContent = "";
  drawCurves();
  source = new EventSource(`/api/jobs/${jobId}/events`);
  source.addEventListener("progress", (ev) => {
    const e = JSON.parse(ev.data);
    if (e.log) $("log").textContent += `[${e.t.toFixed(1)} s] ${e.log}\n`;
    if (e.epoch !== undefined) {
      if (e.phase === "autoencoder") curves.autoencoder.push([e.epoch, e.loss]);
      else { curves.train.push([e.epoch, e.loss]); if (e.val_loss !== undefined) curves.val.push([e.epoch, e.val_loss]); }
      drawCurves();
    }
  });
  source.addEventListener("job", (ev) => {
    const job = JSON.parse(ev.data);
    showJob(job);
    if (!["queued", "running"].includes(job.status)) { source.close(); loadJobs(); loadModels(); }
  });
}

async function drive(modelId) {
  try {
    await postJSON("/api/drive", { driver: `model:${modelId}` });
    location.href = "/";
  } catch (err) { say(err.message); }
}

async function loadJobs() {
  const jobs = (await getJSON("/api/jobs")).filter((j) => j.kind !== "eval");
  $("jobs").innerHTML = "";
  for (const j of jobs) {
    const tr = document.createElement("tr");
    for (const v of [j.id, j.params.controller, j.status, `${Math.round(100 * j.progress)}%`, j.result ? j.result.model_id : (j.error || ""), new Date(j.created_at).toLocaleString()]) {
      const td = document.createElement("td"); td.textContent = v; tr.appendChild(td);
    }
    tr.style.cursor = "pointer";
    tr.onclick = () => follow(j.id);
    $("jobs").appendChild(tr);
  }
  return jobs;
}

async function loadModels() {
  const models = await getJSON("/api/models");
  $("models").innerHTML = "";
  $("ae-id").length = 1;
  for (const m of models) {
    if (m.kind === "autoencoder") {
      const o = document.createElement("option"); o.value = m.id; o.textContent = m.id; $("ae-id").appendChild(o);
    }
    const tr = document.createElement("tr");
    const mm = m.metrics || {};
    const acc = mm.val_command_accuracy;
    for (const v of [m.id, m.kind, mm.val_mse !== undefined && mm.val_mse !== null ? mm.val_mse.toFixed(1) : (mm.val_reconstruction_mse?.toFixed?.(3) ?? "–"), acc !== undefined && acc !== null ? `${(100 * acc).toFixed(1)}%` : "–", mm.train_frames ?? mm.frames ?? "–"]) {
      const td = document.createElement("td"); td.textContent = v; tr.appendChild(td);
    }
    const td = document.createElement("td");
    if (m.kind !== "autoencoder") {
      const b = document.createElement("button"); b.textContent = "Drive"; b.onclick = () => drive(m.id); td.appendChild(b);
      const e = document.createElement("a"); e.textContent = " Evaluate"; e.href = `/eval?model=${encodeURIComponent(m.id)}`; td.appendChild(e);
    }
    tr.appendChild(td);
    $("models").appendChild(tr);
  }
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
    follow(job.id);
    loadJobs();
  } catch (err) { say(err.message); }
});

$("cancel").addEventListener("click", async () => {
  const id = $("job-title").textContent.split(" ")[0];
  try { await postJSON(`/api/jobs/${id}/cancel`); } catch (err) { say(err.message); }
});

getJSON("/api/training/defaults").then((d) => { $("defaults").textContent = JSON.stringify(d, null, 2); });
loadModels();
loadJobs().then((jobs) => { if (jobs.length) follow(jobs[0].id); });
