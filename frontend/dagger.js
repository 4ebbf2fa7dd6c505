// Training page, DAgger section: start a DAgger job (the model drives watched by the expert,
// is retrained on the takeovers and validated on the Train world) and chart it round by round.
import { $, el, option, say } from "/static/lib/dom.js";
import { getJSON, postJSON } from "/static/lib/http.js";
import { active } from "/static/lib/jobs.js";

const CHART_HEIGHT = 220;
const axis = { stroke: "#bbb", grid: { stroke: "#2b2f36" }, ticks: { stroke: "#444" } };

/** A uPlot chart by round in `figure`: `series` [{label, stroke, scale}], axes titled. */
function roundChart(figure, series, titles) {
  const scales = { x: { time: false } };
  for (const s of series) scales[s.scale] = { auto: true, range: (u, lo, hi) => [0, Math.max(hi, 1)] };
  const right = series.find((s) => s.scale !== series[0].scale);
  const axes = [
    { ...axis, incrs: [1, 2, 5, 10], size: 34 },
    { ...axis, scale: series[0].scale, size: 56 },
  ];
  if (right) axes.push({ ...axis, scale: right.scale, side: 1, size: 56, grid: { show: false } });
  const opts = {
    width: Math.max(figure.clientWidth, 200), height: CHART_HEIGHT, scales, axes,
    series: [{ label: "round" }, ...series.map((s) => ({ ...s, width: 2, points: { size: 7 } }))],
  };
  const data = [[], ...series.map(() => [])];
  const plot = new uPlot(opts, data, figure);
  // Axis titles as page text, as on the loss charts (uPlot's own are drawn on the canvas).
  [...plot.root.querySelectorAll(".u-axis")].forEach((box, i) => {
    const t = el("span", titles[i], `axis-title ${i === 0 ? "x" : "y"}`);
    if (i === 2) Object.assign(t.style, { right: "auto", left: "100%", marginLeft: "8px" });
    box.appendChild(t);
  });
  new ResizeObserver(() => { if (figure.clientWidth) plot.setSize({ width: figure.clientWidth, height: CHART_HEIGHT }); }).observe(figure);
  return {
    set(rows, pick) {
      data[0] = rows.map((r) => r.round);
      series.forEach((s, i) => { data[i + 1] = rows.map((r) => pick[i](r)); });
      figure.hidden = rows.length === 0;
      plot.setData(data);
    },
  };
}

const failures = roundChart($("dg-val-chart"), [
  { label: "falls", stroke: "#ef5350", scale: "n" },
  { label: "too near (steps)", stroke: "#ffb74d", scale: "n" },
], ["round", "validation failures", ""]);
const data = roundChart($("dg-data-chart"), [
  { label: "frames added", stroke: "#4fc3f7", scale: "frames" },
  { label: "takeover share (%)", stroke: "#aed581", scale: "pct" },
], ["round", "frames added", "takeover share (%)"]);

let rows = [];
let source = null;
let chosen = null;  // the round a finished job chose: its best on validation, the loop's model
let scrollToRows = false;  // "Show the rounds": bring them into view once they have come

function render() {
  failures.set(rows, [(r) => r.val.falling, (r) => r.val.too_near_wall]);
  data.set(rows, [(r) => r.frames_added, (r) => (r.takeover_share === null ? null : 100 * r.takeover_share)]);
  $("dg-results").hidden = rows.length === 0;  // a card of its own: the table is wide
  if (scrollToRows && rows.length) { scrollToRows = false; $("dg-results").scrollIntoView(); }
  const table = $("dg-rounds");
  table.replaceChildren(...rows.map((r) => {
    const tr = el("tr");
    const share = r.takeover_share === null ? "–" : `${(100 * r.takeover_share).toFixed(1)}%`;
    const best = r.round === chosen;
    tr.classList.toggle("chosen", best);
    if (best) tr.title = "the loop's model: its round that validated best";
    for (const v of [best ? `${r.round} (best)` : r.round, r.model_id, r.frames_added, share, r.val.falling, r.val.too_near_wall, r.val.lost_trajectory, r.val.too_far_wall]) tr.appendChild(el("td", String(v)));
    tr.children[1].className = "model-id";  // a long id wraps instead of widening the table
    return tr;
  }));
}

/** A finished DAgger job in the page's result box: its model (the round that validated best),
 *  and where the rounds are. */
export function daggerResult(job, box) {
  const rounds = job.result.rounds || [];
  const last = rounds[rounds.length - 1];
  const chosen = job.result.chosen_round ?? last.round;
  box.appendChild(el("div", `${rounds.length - 1} rounds, ${last.frames_total_added} frames added; best on validation: round ${chosen}, model ${job.result.model_id}`));
  const b = el("button", "Show the rounds");
  b.onclick = () => { follow(job.id); scrollToRows = true; };
  box.appendChild(b);
}

/** Follow DAgger job `id`: every round it has reported so far, then each new one. */
function follow(id) {
  if (source) source.close();
  rows = [];
  chosen = null;
  render();
  $("dg-job").textContent = `job ${id}`;
  $("dg-results-job").textContent = `· job ${id}`;
  source = new EventSource(`/api/jobs/${id}/events`);
  source.addEventListener("progress", (ev) => {
    const e = JSON.parse(ev.data);
    if (e.phase === "dagger" && e.row) { rows.push(e.row); render(); }
  });
  source.addEventListener("job", (ev) => {
    const job = JSON.parse(ev.data);
    $("dg-job").textContent = `job ${id} · ${job.status} · ${Math.round(100 * job.progress)}%${job.error ? ` · ${job.error}` : ""}`;
    const best = job.result?.chosen_round;
    if (best !== undefined && best !== chosen) { chosen = best; render(); }
    if (!active(job)) source.close();
  });
}

/** Comma-separated entries of a text field, trimmed, the empty ones left out. */
function list(text) {
  return text.split(",").map((t) => t.trim()).filter(Boolean);
}

async function load() {
  const [defaults, kinds, models, jobs, worlds, state] = await Promise.all([
    getJSON("/api/dagger/defaults"), getJSON("/api/kinds"), getJSON("/api/models"),
    getJSON("/api/jobs"), getJSON("/api/worlds"), getJSON("/api/state")]);
  if (state.world && !worlds.includes(state.world)) worlds.push(state.world);  // the served world
  for (const w of worlds) $("dg-world").appendChild(option(w));
  $("dg-world").value = worlds.includes(defaults.world) ? defaults.world : worlds[0];
  for (const k of kinds) $("dg-controller").appendChild(option(k.kind, k.label));
  $("dg-controller").value = defaults.controller;
  for (const m of models) if (m.kind !== "autoencoder") $("dg-base").appendChild(option(m.id));
  $("dg-rounds-n").value = defaults.rounds; $("dg-frames").value = defaults.frames_per_round;
  $("dg-mode").value = defaults.mode; $("dg-seed").value = defaults.seed;
  $("dg-val-steps").value = defaults.val_steps;
  $("dg-val-starts").placeholder = defaults.val_starts.join(", ");
  const last = jobs.find((j) => j.kind === "dagger");
  if (last) follow(last.id);
}

$("dagger-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const body = {
    kind: "dagger",
    controller: $("dg-controller").value,
    rounds: Number($("dg-rounds-n").value),
    frames_per_round: Number($("dg-frames").value),
    mode: $("dg-mode").value,
    world: $("dg-world").value,
    seed: Number($("dg-seed").value || 0),
    val_steps: Number($("dg-val-steps").value),
    base_model: $("dg-base").value || null,
    demos: $("dg-demos").value.trim() || "tag=demo",
  };
  if ($("dg-epochs").value) body.epochs = Number($("dg-epochs").value);
  const more = list($("dg-more-worlds").value), val = list($("dg-val-worlds").value);
  if (more.length) body.more_worlds = more;
  if (val.length) body.val_worlds = val;
  const starts = list($("dg-val-starts").value);
  if (starts.length) {
    if (!starts.every((t) => /^[0-9]+$/.test(t))) { say(`validation start poses are whole numbers from 0: ${starts.join(", ")}`); return; }
    body.val_starts = starts.map(Number);
  }
  try {
    const job = await postJSON("/api/jobs", body);
    say(`job ${job.id} started: DAgger`);
    follow(job.id);
    // The page's job panel follows it too: progress, time left, cancel, result.
    window.dispatchEvent(new CustomEvent("job-started", { detail: job.id }));
  } catch (err) { say(err.message); }
});

load().catch((err) => say(err.message));
