// Evaluation page: start evaluation jobs, follow them, Table I beside the paper, leaderboard.
import { getJSON, postJSON } from "/static/http.js";

const $ = (id) => document.getElementById(id);
let source = null;

function say(text) { $("message").textContent = text; }

function el(tag, text, cls) {
  const e = document.createElement(tag);
  if (text !== undefined) e.textContent = text;
  if (cls) e.className = cls;
  return e;
}

const pm = (m, s) => `${m.toFixed(1)} ± ${s.toFixed(1)}`;

function showJob(job) {
  $("job-title").textContent = `${job.id} · ${job.params.model} on ${job.params.world}`;
  $("bar").style.width = `${Math.round(100 * job.progress)}%`;
  $("job-status").textContent = `${job.status}${job.error ? " · " + job.error : ""} · ${Math.round(100 * job.progress)}%`;
  $("cancel").hidden = !["queued", "running"].includes(job.status);
}

function follow(jobId) {
  if (source) source.close();
  $("log").textContent = "";
  source = new EventSource(`/api/jobs/${jobId}/events`);
  source.addEventListener("progress", (ev) => {
    const e = JSON.parse(ev.data);
    if (e.log) $("log").textContent += `[${e.t.toFixed(1)} s] ${e.log}\n`;
  });
  source.addEventListener("job", (ev) => {
    const job = JSON.parse(ev.data);
    showJob(job);
    if (!["queued", "running"].includes(job.status)) {
      source.close();
      loadJobs();
      if (job.status === "succeeded") { $("table-world").value = job.params.world; loadTable(); }
    }
  });
}

async function loadJobs() {
  const jobs = (await getJSON("/api/jobs")).filter((j) => j.kind === "eval");
  $("jobs").innerHTML = "";
  for (const j of jobs) {
    const tr = el("tr");
    const falls = j.metrics?.mean ? `falls ${j.metrics.mean.failures.falling.toFixed(1)}/run` : (j.error || "");
    for (const v of [j.id, j.params.model, j.params.world, j.status, `${Math.round(100 * j.progress)}%`, falls]) tr.appendChild(el("td", v));
    tr.style.cursor = "pointer";
    tr.onclick = () => follow(j.id);
    $("jobs").appendChild(tr);
  }
  return jobs;
}

function renderTable(data) {
  const t = data.table, table = $("table-one");
  table.innerHTML = "";
  const head = el("tr");
  head.appendChild(el("th", "failure (mean ± std per run)"));
  for (const c of t.columns) {
    head.appendChild(el("th", `${c.label} (${t.runs[c.key]} runs)`));
    if (["sdl", "rdl", "mlp-lstm"].includes(c.key)) head.appendChild(el("th", `${c.label} paper`, "paper"));
  }
  const thead = el("thead"); thead.appendChild(head); table.appendChild(thead);
  const body = el("tbody");
  for (const r of t.rows) {
    const tr = el("tr"); tr.appendChild(el("td", r.label));
    for (const c of t.columns) {
      const cell = r.cells[c.key];
      tr.appendChild(el("td", pm(cell.mean, cell.std)));
      if (["sdl", "rdl", "mlp-lstm"].includes(c.key)) tr.appendChild(el("td", cell.paper === null ? "–" : String(cell.paper), "paper"));
    }
    body.appendChild(tr);
  }
  table.appendChild(body);
  if (!t.columns.length) { const tr = el("tr"); tr.appendChild(el("td", "no evaluations on this world yet")); body.appendChild(tr); }
  $("claim").innerHTML = "";
  if (data.claim.holds === null) $("claim").appendChild(el("li", `The paper's claim: ${data.claim.why}.`));
  for (const c of data.claim.checks) $("claim").appendChild(el("li", `${c.holds ? "✔" : "✘"} ${c.check}: ${c.detail}`, c.holds ? "ok" : "bad"));
  $("figures").innerHTML = "";
  for (const id of data.evaluations) showFigure(id);
}

function showFigure(id, first) {
  const fig = el("figure");
  const img = el("img"); img.src = `/api/evaluations/${encodeURIComponent(id)}/figure.png`; img.alt = `trajectories of ${id}`; img.loading = "lazy";
  fig.appendChild(img); fig.appendChild(el("figcaption", id));
  if (first) $("figures").prepend(fig); else $("figures").appendChild(fig);
}

function renderBoard(rows) {
  $("board").innerHTML = "";
  for (const r of rows) {
    const tr = el("tr"), f = r.mean.failures, s = r.std.failures;
    for (const v of [r.rank, r.model, r.controller, r.group || "", `${r.runs} × ${r.steps}`, pm(f.falling, s.falling), pm(f.too_near_wall, s.too_near_wall), pm(f.lost_trajectory, s.lost_trajectory), r.mean.distance_m.toFixed(0), r.mean.pits_met == null ? "–" : r.mean.pits_met.toFixed(1)]) tr.appendChild(el("td", v));
    const td = el("td"), b = el("button", "Figure"); b.onclick = () => showFigure(r.id, true); td.appendChild(b); tr.appendChild(td);
    $("board").appendChild(tr);
  }
  if (!rows.length) { const tr = el("tr"); tr.appendChild(el("td", "nothing evaluated on this world yet")); $("board").appendChild(tr); }
}

async function loadTable() {
  const world = $("table-world").value, group = $("table-source").value;
  const q = new URLSearchParams({ world }); if (group) q.set("group", group);
  try {
    const data = await getJSON(`/api/evaluations/table?${q}`);
    const src = $("table-source"), keep = src.value;
    src.length = 1;
    for (const g of data.groups) { const o = el("option", `group ${g}`); o.value = g; src.appendChild(o); }
    src.value = data.groups.includes(keep) ? keep : "";
    renderTable(data); renderBoard(data.leaderboard);
  } catch (err) { say(err.message); }
}

async function init() {
  const [models, worlds, state] = await Promise.all([getJSON("/api/models"), getJSON("/api/worlds"), getJSON("/api/state")]);
  if (state.world && !worlds.includes(state.world)) worlds.push(state.world);  // the served world
  for (const m of models.filter((m) => m.kind !== "autoencoder")) {
    const o = el("option", `${m.id} (${m.kind})`); o.value = m.id; $("model").appendChild(o);
  }
  for (const w of worlds) {
    for (const sel of [$("world"), $("table-world")]) { const o = el("option", w); o.value = w; sel.appendChild(o); }
  }
  const want = new URLSearchParams(location.search).get("model");
  if (want) $("model").value = want;
  if (worlds.includes("test")) { $("world").value = "test"; $("table-world").value = "test"; }
  loadTable();
  const jobs = await loadJobs();
  const active = jobs.find((j) => ["queued", "running"].includes(j.status));
  if (active) follow(active.id);
}

$("eval-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const body = {
    kind: "eval", model: $("model").value, world: $("world").value,
    runs: Number($("runs").value || 5), steps: Number($("steps").value || 1800),
    seed: Number($("seed").value || 0), group: $("group").value.trim() || null,
  };
  try {
    const job = await postJSON("/api/jobs", body);
    say(`evaluation job ${job.id} started`);
    follow(job.id); loadJobs();
  } catch (err) { say(err.message); }
});

$("cancel").addEventListener("click", async () => {
  const id = $("job-title").textContent.split(" ")[0];
  try { await postJSON(`/api/jobs/${id}/cancel`); } catch (err) { say(err.message); }
});
$("table-world").addEventListener("change", loadTable);
$("table-source").addEventListener("change", loadTable);

init().catch((err) => say(err.message));
