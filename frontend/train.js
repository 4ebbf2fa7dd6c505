// Training page: collect demonstrations with the expert, check the data, start training jobs,
// follow one live over server-sent events (progress, loss charts, warnings), list jobs and models.
import { openCard, shippedBadge } from "/static/lib/card.js";
import { $, el, option, row, say } from "/static/lib/dom.js";
import { daggerResult } from "/static/dagger.js";
import { getJSON, postJSON } from "/static/lib/http.js";
import { active, fmtTime, jobPanel, progressText } from "/static/lib/jobs.js";
import { mountNav } from "/static/lib/nav.js";

const CHART_HEIGHT = 240;
const EPOCH_STEPS = [1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 5000, 10000, 20000, 50000];
const LOSS_UNITS = { "deg²": "loss: MSE (deg²)", nats: "loss: cross-entropy (nats)" };

/** A uPlot chart of training and validation loss by epoch in `figure`, sized to its width. */
function lossChart(figure, yTitle) {
  const axis = { label: "", stroke: "#bbb", grid: { stroke: "#2b2f36" }, ticks: { stroke: "#444" } };
  let epochs = 1;  // the x axis spans the epochs the run will train, so the curve grows across it
  const opts = {
    width: Math.max(figure.clientWidth, 200), height: CHART_HEIGHT,
    scales: { x: { time: false, range: () => [1, Math.max(epochs, 2)] } },
    series: [
      { label: "epoch" },
      { label: "training", stroke: "#4fc3f7", width: 2 },
      { label: "validation", stroke: "#ffb74d", width: 2, spanGaps: true },
    ],
    axes: [{ ...axis, incrs: EPOCH_STEPS, size: 34 }, { ...axis, size: 64 }],
  };
  const data = [[], [], []];
  const plot = new uPlot(opts, data, figure);
  // The axis titles are text of the page, in uPlot's axis boxes (it draws its own on the
  // canvas, where neither a screen reader nor a test can read them); label "" keeps their room.
  const titles = [...plot.root.querySelectorAll(".u-axis")].map((box, i) => {
    const t = el("span", i === 0 ? "epoch" : yTitle, `axis-title ${i === 0 ? "x" : "y"}`);
    box.appendChild(t);
    return t;
  });
  new ResizeObserver(() => { if (figure.clientWidth) plot.setSize({ width: figure.clientWidth, height: CHART_HEIGHT }); }).observe(figure);
  return {
    push(epoch, total, loss, val) {
      epochs = total;
      data[0].push(epoch); data[1].push(loss); data[2].push(val ?? null);
      figure.hidden = false;
      plot.setData(data);
    },
    clear() { for (const d of data) d.length = 0; plot.setData(data); figure.hidden = true; },
    yTitle(text) { titles[1].textContent = text; },
  };
}

const charts = {
  autoencoder: lossChart($("ae-chart"), "MSE (standardised depth²)"),
  controller: lossChart($("ctl-chart"), "loss"),
};

function onProgress(e) {
  if (e.loss_unit) charts.controller.yTitle(LOSS_UNITS[e.loss_unit] || `loss (${e.loss_unit})`);
  if (e.epoch === undefined) return;
  const chart = e.phase === "autoencoder" ? charts.autoencoder : charts.controller;
  chart.push(e.epoch, e.epochs, e.loss, e.val_loss);
}

function jobName(job) {
  if (job.kind === "dagger") return `DAgger ${job.params.controller} (${job.params.mode})`;
  return job.kind === "collect" ? "collect with the expert" : job.params.controller;
}

function jobStatus(job) {
  const parts = [job.status];
  if (job.phase) parts.push(job.phase);
  if (job.kind === "collect") parts.push(`${Math.round(job.progress * job.params.frames)} of ${job.params.frames} frames`);
  parts.push(`${Math.round(100 * job.progress)}%`);
  if (active(job)) parts.push(`${fmtTime(job.eta_s)} left`);
  if (job.error) parts.push(job.error);
  return parts.join(" · ");
}

function warningList(warnings) {
  const ul = el("ul", undefined, "warnings");
  for (const w of warnings) {
    const li = el("li", w.message);
    li.appendChild(el("div", `→ ${w.advice}`, "advice"));
    ul.appendChild(li);
  }
  return ul;
}

const count = (n, noun) => `${n} ${noun}${n === 1 ? "" : "s"}`;
const pct = (v) => (v === null || v === undefined ? "–" : `${(100 * v).toFixed(1)}%`);
const num = (v, d) => (v === null || v === undefined ? "–" : v.toFixed(d));

function trainResult(job) {
  const m = job.metrics || {}, box = $("result");
  box.appendChild(el("div", `model ${job.result.model_id} (${job.result.controller})`));
  box.appendChild(el("div", `validation MSE ${num(m.val_mse, 1)} deg², command accuracy ${pct(m.val_command_accuracy)}`));
  box.appendChild(el("div", `training MSE ${num(m.train_mse, 1)} deg², command accuracy ${pct(m.train_command_accuracy)}`));
  box.appendChild(el("div", `${count(m.train_frames, "training frame")} in ${count(m.train_episodes, "episode")}, ${count(m.val_frames, "validation frame")} in ${count(m.val_episodes, "episode")}; trained in ${fmtTime(m.train_seconds)}`));
  box.appendChild(el("div", `labeler edits used: ${m.relabelled_frames ?? 0} frames relabelled, ${m.excluded_frames ?? 0} excluded`));
  const b = el("button", "Drive with it"); b.onclick = () => drive(job.result.model_id);
  box.appendChild(b);
}

function collectResult(job) {
  const m = job.metrics || {}, box = $("result");
  const eps = job.result.episodes;
  const ids = eps.length ? ` (${eps[0].id}–${eps[eps.length - 1].id})` : "";
  box.appendChild(el("div", `recorded ${count(m.frames, "frame")} in ${count(m.episodes, "episode")}${ids} in ${fmtTime(m.wall_s)}, ${m.frames_per_s} frames/s`));
  const b = el("button", "Train on them");
  b.onclick = () => { $("episodes").value = job.result.selector; checkData(); $("episodes").focus(); };
  box.appendChild(b);
}

function showResult(job) {
  const box = $("result");
  const done = job.result && (job.status === "succeeded" || (job.kind === "collect" && job.status === "cancelled"));
  box.hidden = !done;
  if (!done) return;
  box.innerHTML = "";
  const warnings = job.result.warnings || [];
  box.classList.toggle("warn", warnings.length > 0);
  if (job.kind === "collect") collectResult(job);
  else if (job.kind === "dagger") daggerResult(job, box);
  else trainResult(job);
  if (warnings.length) {
    box.prepend(el("div", `${warnings.length === 1 ? "1 warning" : `${warnings.length} warnings`}: this result needs care`, "warn-head"));
    box.appendChild(warningList(warnings));
  }
}

const panel = jobPanel({
  keep: (j) => j.kind !== "eval",
  title: (job) => `${job.id} · ${jobName(job)}`,
  status: jobStatus,
  cells: (j) => [j.id, jobName(j), j.status, progressText(j), outcome(j), new Date(j.created_at).toLocaleString()],
  empty: "no jobs yet: collect demonstrations, or start a training or DAgger job",
  onJob: showResult,
  onEvent: onProgress,
  onStart: () => { charts.autoencoder.clear(); charts.controller.clear(); charts.controller.yTitle("loss"); },
  onEnd: () => { panel.load(); loadModels(); checkData(); },
});

function outcome(j) {
  if (j.error && j.status !== "cancelled") return j.error;
  if (j.kind === "collect" && j.metrics) return `${j.metrics.frames} frames, ${j.metrics.episodes} episodes`;
  if (j.result && j.result.model_id) return j.result.warnings?.length ? `${j.result.model_id} (${j.result.warnings.length} warnings)` : j.result.model_id;
  return j.error || "";
}

async function drive(modelId) {
  try {
    await postJSON("/api/drive", { driver: `model:${modelId}` });
    location.href = "/";
  } catch (err) { say(err.message); }
}

function modelRow(m) {
  const mm = m.metrics || {};
  const mse = mm.val_mse !== undefined && mm.val_mse !== null ? mm.val_mse.toFixed(1) : (mm.val_reconstruction_mse?.toFixed?.(3) ?? "–");
  const tr = row([m.id, m.kind, mse, pct(mm.val_command_accuracy), mm.train_frames ?? mm.frames ?? "–"]);
  tr.children[0].className = "model-id";  // a long id wraps instead of widening the table
  if (m.shipped) tr.children[0].append(" ", shippedBadge());
  const td = el("td", undefined, "actions");
  const card = el("button", "Card"); card.title = "the model card: data, seed, how it was made, its evaluation";
  card.onclick = () => openCard(m.id); td.appendChild(card);
  if (m.kind !== "autoencoder") {
    const b = el("button", "Drive"); b.onclick = () => drive(m.id); td.appendChild(b);
    const e = el("a", "Evaluate"); e.href = `/eval?model=${encodeURIComponent(m.id)}`; td.appendChild(e);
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

// -- the data check: what a job with these fields would train on, and its warnings ----------

let checkSeq = 0;
async function checkData() {
  const seq = ++checkSeq, box = $("check");
  const q = new URLSearchParams({ controller: $("controller").value });
  const episodes = $("episodes").value.trim();
  if (episodes) q.set("episodes", episodes);
  try {
    const c = await getJSON(`/api/training/check?${q}`);
    if (seq !== checkSeq) return;
    const share = Object.entries(c.command_share).sort((a, b) => Number(a[0]) - Number(b[0]))
      .map(([k, v]) => `${Number(k) > 0 ? "+" : ""}${k}° ${Math.round(100 * v)}%`).join(", ");
    box.replaceChildren(el("div", `${count(c.train_frames, "training frame")} in ${count(c.train_episodes, "episode")}, ${count(c.val_frames, "validation frame")} in ${count(c.val_episodes, "episode")}; commands ${share}`));
    box.classList.toggle("warn", c.warnings.length > 0);
    box.classList.toggle("ok", c.warnings.length === 0);
    if (c.warnings.length) box.appendChild(warningList(c.warnings));
    else box.appendChild(el("div", "enough varied data for this controller"));
  } catch (err) {
    if (seq !== checkSeq) return;
    box.replaceChildren(el("div", err.message));
    box.classList.add("warn"); box.classList.remove("ok");
  }
}

let checkTimer = null;
const checkSoon = () => { clearTimeout(checkTimer); checkTimer = setTimeout(checkData, 400); };

// -- forms -----------------------------------------------------------------------------------

function showKindHelp() {
  const chosen = $("controller").selectedOptions[0];
  $("controller-help").textContent = chosen ? chosen.title : "";
}

async function loadForms() {
  const [kinds, defaults, collect, worlds, state] = await Promise.all([
    getJSON("/api/kinds"), getJSON("/api/training/defaults"), getJSON("/api/collect/defaults"),
    getJSON("/api/worlds"), getJSON("/api/state")]);
  if (state.world && !worlds.includes(state.world)) worlds.push(state.world);  // the served world
  for (const k of kinds) { const o = option(k.kind, k.label); o.title = k.help; $("controller").appendChild(o); }
  $("controller").value = defaults.controller;
  showKindHelp();
  $("defaults").textContent = JSON.stringify(defaults, null, 2);
  for (const w of worlds) $("c-world").appendChild(option(w));
  $("c-frames").value = collect.frames; $("c-noise").value = collect.noise;
  $("c-world").value = collect.world; $("c-tag").value = collect.tag;
  $("c-label").value = collect.label; $("c-episode").value = collect.episode_frames;
  $("c-frames-hint").textContent = `${collect.frames} is the size of the paper's data set; about ${Math.ceil(collect.frames / collect.episode_frames)} episodes`;
  checkData();
}

async function submit(body, what) {
  try {
    const job = await postJSON("/api/jobs", body);
    say(`job ${job.id} started: ${what}`);
    panel.follow(job.id);
    panel.load();
  } catch (err) { say(err.message); }
}

$("job-form").addEventListener("submit", (e) => {
  e.preventDefault();
  checkData();
  submit({
    controller: $("controller").value,
    episodes: $("episodes").value.trim() || null,
    autoencoder_episodes: $("ae-episodes").value.trim() || null,
    autoencoder_id: $("ae-id").value || null,
    seed: Number($("seed").value || 0),
    epochs: $("epochs").value ? Number($("epochs").value) : null,
    output_mode: $("mode").value,
  }, "training");
});

$("collect-form").addEventListener("submit", (e) => {
  e.preventDefault();
  submit({
    kind: "collect",
    frames: Number($("c-frames").value),
    noise: Number($("c-noise").value),
    world: $("c-world").value,
    tag: $("c-tag").value.trim() || null,
    label: $("c-label").value,
    episode_frames: $("c-episode").value ? Number($("c-episode").value) : null,
  }, "collecting with the expert");
});

// A job another section of the page started (the DAgger form): the panel follows it.
window.addEventListener("job-started", (e) => { panel.follow(e.detail); panel.load(); });
$("controller").addEventListener("change", () => { showKindHelp(); checkSoon(); });
$("episodes").addEventListener("input", checkSoon);

mountNav();
loadForms().catch((err) => say(err.message));
loadModels();
// The newest job, unless the person has started or picked one meanwhile.
panel.load().then((jobs) => { if (jobs.length && panel.current() === null) panel.follow(jobs[0].id); });
