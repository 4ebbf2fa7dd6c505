// Evaluation page: start evaluation jobs, follow them, Table I beside the paper, the same
// controllers on every world and pooled, leaderboard.
import { $, el, option, row, say } from "/static/lib/dom.js";
import { getJSON, postJSON } from "/static/lib/http.js";
import { active, jobPanel } from "/static/lib/jobs.js";
import { mountNav } from "/static/lib/nav.js";

let paperKinds = new Set();  // Table I columns that have the paper's numbers beside them
// The full reproduction that ships with rdlnav (GET /api/evaluations/reference), null where the
// server has none. Table I shows it, labelled, until this install has evaluated the world.
let reference = null;

const pm = (m, s) => `${m.toFixed(1)} ± ${s.toFixed(1)}`;
/** A Table I cell: mean ± std over seeds, and its 95% bootstrap interval where it has one. */
const pmci = (c) => pm(c.mean, c.std) + (c.ci ? ` [${c.ci[0].toFixed(1)}, ${c.ci[1].toFixed(1)}]` : "");
const pval = (c) => (c.p_value == null ? "" : ` (p = ${c.p_value.toFixed(3)})`);
const PAPER_ROWS = ["falling", "too_near_wall"];  // the counters the paper reports

const BOARD_COLUMNS = 11;  // the leaderboard's columns, which its empty row spans
const jobWorlds = (job) => (job.params.worlds || [job.params.world]).join(" + ");

const panel = jobPanel({
  keep: (j) => j.kind === "eval",
  title: (job) => `${job.id} · ${job.params.model} on ${jobWorlds(job)}`,
  status: (job) => `${job.status}${job.error ? " · " + job.error : ""} · ${Math.round(100 * job.progress)}%`,
  empty: "no evaluations yet: choose a model and worlds, then Start evaluation",
  cells: (j) => [j.id, j.params.model, jobWorlds(j), j.status, `${Math.round(100 * j.progress)}%`, j.metrics?.mean ? `falls ${j.metrics.mean.failures.falling.toFixed(1)} events/run` : (j.error || "")],
  onEnd: (job) => {
    panel.load();
    // Table I shows the job's first world, by the name its runs carry (gen-101 for gen:101),
    // from this install's evaluations.
    if (job.status === "succeeded") {
      $("table-world").value = job.result.world.split("+")[0];
      if (showingReference()) $("table-source").selectedIndex = 0;
      loadTable();
    }
  },
});

function renderTable(data) {
  const t = data.table, table = $("table-one");
  table.innerHTML = "";
  const head = el("tr");
  head.appendChild(el("th", "failure (mean ± std [95% CI] per run)"));
  for (const c of t.columns) {
    head.appendChild(el("th", `${c.label} (${t.runs[c.key]} runs${lengths(t, c.key, " × ")})`));
    if (paperKinds.has(c.key)) head.appendChild(el("th", `${c.label} paper`, "paper"));
  }
  const thead = el("thead"); thead.appendChild(head); table.appendChild(thead);
  const body = el("tbody");
  for (const r of t.rows) {
    const tr = el("tr"); tr.appendChild(el("td", r.label));
    for (const c of t.columns) {
      const cell = r.cells[c.key];
      tr.appendChild(el("td", pmci(cell)));
      if (paperKinds.has(c.key)) tr.appendChild(el("td", cell.paper === null ? "–" : String(cell.paper), "paper"));
    }
    body.appendChild(tr);
  }
  table.appendChild(body);
  if (!t.columns.length) body.appendChild(row(["no evaluations on this world yet"]));
  showSteps(t);
  $("claim").innerHTML = "";
  if (data.claim.holds === null) $("claim").appendChild(el("li", `The paper's claim: ${data.claim.why}.`));
  for (const c of data.claim.checks) $("claim").appendChild(el("li", `${c.holds ? "✔" : "✘"} ${c.check}: ${c.detail}`, c.holds ? "ok" : "bad"));
  $("figures").innerHTML = "";
  for (const f of data.figures || []) showFigure(f.id, false, f.url);
  renderWorlds(data.per_world || {}, data.world);
}

/** The chosen evaluations on every world they cover and pooled: the paper's counters per
 * controller, and the claim's checks with their p-values on each. */
function renderWorlds(perWorld, current) {
  const worlds = Object.keys(perWorld), table = $("per-world");
  table.innerHTML = "";
  $("worlds-card").hidden = worlds.length <= 2;  // one world and its pooled copy
  if (worlds.length <= 2) return;
  const name = (w) => (w === "pooled" ? "all worlds pooled" : w === current ? `${w} (shown above)` : w);
  const head = el("tr");
  for (const text of ["controller", "failure (mean ± std [95% CI] per run)", ...worlds.map(name)]) head.appendChild(el("th", text));
  const thead = el("thead"); thead.appendChild(head); table.appendChild(thead);
  const body = el("tbody"), kinds = [];
  for (const w of worlds) for (const c of perWorld[w].table.columns) if (!kinds.some((k) => k.key === c.key)) kinds.push(c);
  for (const kind of kinds) {
    for (const key of PAPER_ROWS) {
      const rowOf = (w) => perWorld[w].table.rows.find((r) => r.key === key);
      const named = worlds.map(rowOf).find(Boolean);
      if (!named) continue;
      const tr = el("tr"); tr.appendChild(el("td", kind.label)); tr.appendChild(el("td", named.label));
      for (const w of worlds) { const c = rowOf(w)?.cells[kind.key]; tr.appendChild(el("td", c ? pmci(c) : "–")); }
      body.appendChild(tr);
    }
  }
  table.appendChild(body);
  $("world-claims").innerHTML = "";
  for (const w of worlds) {
    const claim = perWorld[w].claim;
    if (claim.holds === null) continue;
    const checks = claim.checks.map((c) => `${c.holds ? "✔" : "✘"} ${c.check}${pval(c)}`).join("; ");
    $("world-claims").appendChild(el("li", `${name(w)}: ${checks}`, claim.holds ? "ok" : "bad"));
  }
}

/** " × 200 steps" for a column whose runs say how long they were, else "". */
function lengths(t, key, before) {
  const steps = (t.steps || {})[key] || [];
  return steps.length ? `${before}${steps.join(" or ")} steps` : "";
}

/** The runs' steps per run beside the paper's, a caveat when they differ, and each row's unit. */
function showSteps(t) {
  const known = t.columns.filter((c) => lengths(t, c.key, ""));
  const steps = known.length && !t.caveat
    ? ` Steps per run: ${known.map((c) => `${c.label} ${lengths(t, c.key, "")}`).join(", ")}, as in the paper.`
    : "";
  $("table-steps").textContent = `Each row counts events (a fall or a lost trajectory, after which the robot is put back on the route) or control steps, as its name says.${steps}`;
  $("caveat").hidden = !t.caveat;
  $("caveat").textContent = t.caveat ? `Caveat: ${t.caveat}` : "";
  const units = Object.fromEntries(t.rows.filter((r) => r.unit).map((r) => [r.key, r.unit]));
  for (const th of document.querySelectorAll("th[data-row]")) {
    const name = th.textContent.replace(/ \(.*\)$/, "");
    th.textContent = units[th.dataset.row] ? `${name} (${units[th.dataset.row]})` : name;
  }
}

function showFigure(id, first, url) {
  const fig = el("figure");
  const img = el("img"); img.src = url || `/api/evaluations/${encodeURIComponent(id)}/figure.png`; img.alt = `trajectories of ${id}`; img.loading = "lazy";
  fig.appendChild(img); fig.appendChild(el("figcaption", id));
  if (first) $("figures").prepend(fig); else $("figures").appendChild(fig);
}

function renderBoard(rows) {
  $("board").innerHTML = "";
  for (const r of rows) {
    const f = r.mean.failures, s = r.std.failures;
    const tr = row([r.rank, r.model, r.controller, r.group || "", `${r.runs} × ${r.steps}`, pm(f.falling, s.falling), pm(f.too_near_wall, s.too_near_wall), pm(f.lost_trajectory, s.lost_trajectory), r.mean.distance_m.toFixed(0), r.mean.pits_met == null ? "–" : r.mean.pits_met.toFixed(1)]);
    const td = el("td"), b = el("button", "Figure"); b.onclick = () => showFigure(r.id, true); td.appendChild(b); tr.appendChild(td);
    $("board").appendChild(tr);
  }
  if (!rows.length) {
    const tr = row(["nothing evaluated on this world yet"]);
    tr.firstChild.colSpan = BOARD_COLUMNS;
    $("board").appendChild(tr);
  }
}

/** The source menu's entry for the shipped reproduction. */
function referenceOption() {
  const o = option("", "the reproduction shipped with rdlnav (reference)");
  o.dataset.reference = "1";
  return o;
}

const showingReference = () => $("table-source").selectedOptions[0]?.dataset.reference === "1";

/** Table I, its figures and the leaderboard of the chosen world. With `auto`, Table I shows
 * the shipped reference where this install has not evaluated the world (a fresh install). */
async function loadTable(auto = false) {
  const world = $("table-world").value, src = $("table-source");
  const wantReference = showingReference(), group = wantReference ? "" : src.value;
  const q = new URLSearchParams({ world }); if (group) q.set("group", group);
  try {
    const data = await getJSON(`/api/evaluations/table?${q}`);
    const offered = reference !== null && reference.world === world;
    src.length = 1;
    if (offered) src.appendChild(referenceOption());
    for (const g of data.groups) src.appendChild(option(g, `group ${g}`));
    const ownNone = !data.table.columns.length && !group;
    const useReference = offered && (wantReference || (auto && ownNone));
    if (useReference) src.selectedIndex = 1;
    else src.value = data.groups.includes(group) ? group : "";
    if (useReference) renderReference(reference); else renderTable(data);
    showReference(useReference);
    renderBoard(data.leaderboard);
  } catch (err) { say(err.message); }
}

/** The shipped reproduction in Table I's place, with its DAgger rounds below. */
function renderReference(ref) {
  renderTable({ table: ref.table, claim: ref.claim, figures: ref.figures, per_world: {}, world: ref.world });
  const day = new Date(ref.created_at).toLocaleDateString("en-GB", { day: "numeric", month: "long", year: "numeric" });
  $("reference-note").textContent = `Reference, not this machine's numbers: a full rdlnav reproduce (unless the server was pointed at another, the one that ships with rdlnav in docs/reproduction), run on ${day} on ${ref.machine} in ${ref.minutes} minutes. Evaluate a model here, or run rdlnav reproduce, to see your own.`;
  renderBeyond(ref.beyond, ref.targets);
}

function showReference(shown) {
  $("reference-note").hidden = !shown;
  $("beyond-card").hidden = !shown || !reference?.beyond.rows.length;
}

/** The DAgger rounds of the reference: frames added, the paper's counters on the Test world
 * and on the generated worlds pooled; then the targets of RDL after DAgger. */
function renderBeyond(beyond, targets) {
  const table = $("beyond"), worlds = beyond.worlds;
  table.innerHTML = "";
  const head = el("tr");
  for (const text of ["controller", "round", "frames added"]) head.appendChild(el("th", text));
  for (const w of worlds) {
    head.appendChild(el("th", `${w}: falls (events)`));
    head.appendChild(el("th", `${w}: too near (steps)`));
  }
  const thead = el("thead"); thead.appendChild(head); table.appendChild(thead);
  const body = el("tbody");
  for (const r of beyond.rows) {
    const cells = [r.label, r.round, r.frames_added == null ? "–" : r.frames_added.toFixed(0)];
    for (const w of worlds) for (const key of PAPER_ROWS) cells.push(r.worlds[w] ? pmci(r.worlds[w][key]) : "–");
    body.appendChild(row(cells));
  }
  table.appendChild(body);
  $("targets").innerHTML = "";
  if (!targets) return;
  $("targets").appendChild(el("li", `${targets.label} after DAgger, its targets: ${targets.holds ? "all hold" : "not all hold"}.`));
  for (const c of targets.checks) $("targets").appendChild(el("li", `${c.holds ? "✔" : "✘"} ${c.check}: ${c.detail}`, c.holds ? "ok" : "bad"));
}

/** The shipped reproduction, or null where the server shows none or cannot read it. */
async function fetchReference() {
  try { return await getJSON("/api/evaluations/reference"); } catch (err) { say(`reference reproduction: ${err.message}`); return null; }
}

async function init() {
  const [models, worlds, state, kinds, ref] = await Promise.all([getJSON("/api/models"), getJSON("/api/worlds/choices"), getJSON("/api/state"), getJSON("/api/kinds"), fetchReference()]);
  reference = ref;
  paperKinds = new Set(kinds.filter((k) => k.paper).map((k) => k.kind));
  if (state.world && !worlds.some((w) => w.world === state.world)) {
    worlds.unshift({ name: state.world, world: state.world, generated: false });  // the served world
  }
  const learned = models.filter((m) => m.kind !== "autoencoder");  // newest first
  for (const m of learned) $("model").appendChild(option(m.id, `${m.id} (${m.kind})`));
  const first = worlds.some((w) => w.name === "test") ? "test" : worlds[0]?.name;
  for (const w of worlds) {
    $("worlds").appendChild(worldBox(w, w.name === first));
    $("table-world").appendChild(option(w.world, w.name));
  }
  // The model the page was opened for (?model=), else the newest: the one just trained, or
  // on a fresh install the shipped RDL; the expert where there is no model.
  const want = new URLSearchParams(location.search).get("model");
  if (want) $("model").value = want;
  else if (learned.length) $("model").value = learned[0].id;
  if (first) $("table-world").value = worlds.find((w) => w.name === first).world;
  loadTable(true);
  const running = (await panel.load()).find(active);
  if (running) panel.follow(running.id);
}

/** A world's checkbox in the form; a generated world says so. */
function worldBox(w, checked) {
  const label = el("label", "", "choice"), box = el("input");
  box.type = "checkbox"; box.value = w.name; box.checked = checked;
  label.title = w.description || "";
  label.append(box, w.generated ? ` ${w.name} (generated)` : ` ${w.name}`);
  return label;
}

/** The start poses typed in the form ("0, 1"), null when empty; throws on anything else. */
function startPoses() {
  const text = $("starts").value.trim();
  if (!text) return null;
  if (!/^\d+(\s*,\s*\d+)*$/.test(text)) throw new Error(`start poses: whole numbers separated by commas (0,1), not ${JSON.stringify(text)}`);
  return text.split(",").map(Number);
}

$("eval-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const worlds = [...document.querySelectorAll("#worlds input:checked")].map((b) => b.value);
  if (!worlds.length) { say("choose at least one world"); return; }
  let starts;
  try { starts = startPoses(); } catch (err) { say(err.message); return; }
  const body = {
    kind: "eval", model: $("model").value, world: worlds[0], worlds, starts,
    runs: Number($("runs").value || 5), steps: Number($("steps").value || 1800),
    seed: Number($("seed").value || 0), group: $("group").value.trim() || null,
  };
  try {
    const job = await postJSON("/api/jobs", body);
    say(`evaluation job ${job.id} started`);
    panel.follow(job.id); panel.load();
  } catch (err) { say(err.message); }
});

$("table-world").addEventListener("change", () => loadTable(true));
$("table-source").addEventListener("change", () => loadTable());

mountNav();
init().catch((err) => say(err.message));
