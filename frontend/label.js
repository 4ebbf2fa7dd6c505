// The labeler: episode table, then one episode's images, map and timeline, scrubbing and
// keyboard labelling. Drawing lives in label/draw.js.

import { $, el, emptyRow, row, say, typing } from "/static/lib/dom.js";
import { getJSON, postJSON } from "/static/lib/http.js";
import { mountNav } from "/static/lib/nav.js";
import { COLORS, FAILURE_COLORS, MISMATCH, drawColour, drawMap, drawTimeline, frameAt, heat } from "/static/label/draw.js";

// What each command means, in the order a reader meets them: a heading change in degrees.
const MEANING = { "-20": "turn right", "0": "straight", "30": "turn left" };
const FAILURE_NAMES = { falling: "fall", too_near_wall: "too near", too_far_wall: "too far", lost_trajectory: "lost" };
let sort = "-id";
let episode = null;   // the episode row
let tracks = null;    // GET /tracks
let expert = null;    // expert commands, when compared
let cursor = 0;
let sel = null;       // [start, end] positions
let anchor = null;
let playing = null;
let geometry = null;

// -- words -----------------------------------------------------------------------------------------

/** A command as the page writes it: "+30 turn left", "0 straight", "−20 turn right". */
function named(c) {
  const sign = c > 0 ? "+" : (c < 0 ? "−" : "");
  const meaning = MEANING[String(c)];
  return `${sign}${Math.abs(c)}${meaning ? " " + meaning : "°"}`;
}

/** The effective label of the frame at position i: its command, and whether it is excluded. */
function labelOf(i) {
  const c = tracks.command[i], rec = tracks.recorded[i];
  const was = c === rec ? "" : ` (recorded ${named(rec)})`;
  return `${named(c)}${was}${tracks.included[i] ? "" : ", excluded"}`;
}

function frames(start, end) { return start === end ? `frame ${start}` : `frames ${start}–${end}`; }

/** What an edit does, in words. */
function describe(e) {
  const f = frames(e.start, e.end);
  switch (e.kind) {
    case "command": return `${f} labelled ${named(e.value.command)}`;
    case "exclude": return `${f} excluded from training`;
    case "include": return `${f} included in training`;
    case "trim": return `episode trimmed to ${f}`;
    case "tag": return `${f} tagged “${e.value.tag}”`;
    default: return `${e.kind} ${f}`;
  }
}

/** Replace the message with what was done and the current frame's effective label. */
function report(done) { say(`${done} · frame ${tracks.index[cursor]} is now ${labelOf(cursor)}`); }

function tableSay(text) { $("table-message").textContent = text; }

// -- episode table -------------------------------------------------------------------------------

async function loadTable() {
  const q = new URLSearchParams({ sort });
  for (const [k, id] of [["world", "f-world"], ["tag", "f-tag"], ["split", "f-split"], ["status", "f-status"]]) if ($(id).value) q.set(k, $(id).value);
  if ($("f-deleted").checked) q.set("deleted", "true");
  const rows = await getJSON(`/api/episodes/table?${q}`);
  const body = $("episodes");
  body.innerHTML = "";
  for (const r of rows) {
    const tr = row([r.id, r.world, r.operator || "", new Date(r.started_at).toLocaleString(), r.duration_s ? `${Math.round(r.duration_s)} s` : "–",
      r.frames, r.status, (r.tags || []).join(", "), r.split || "", r.failures.falling, r.failures.too_near_wall, r.failures.too_far_wall,
      `${r.commands["-20"]} / ${r.commands["0"]} / ${r.commands["30"]}`]);
    tr.dataset.id = r.id;
    if (episode && episode.id === r.id) tr.className = "current";
    const cb = el("input"); cb.type = "checkbox"; cb.className = "pick"; cb.value = r.id; cb.setAttribute("aria-label", `check episode ${r.id}`);
    const td0 = el("td"); td0.appendChild(cb); tr.prepend(td0);
    tr.addEventListener("click", (e) => { if (e.target.className !== "pick") openEpisode(r); });
    body.appendChild(tr);
  }
  const open = episode ? ` · episode ${episode.id} open` : " · click a row to open it";
  $("episodes-summary").textContent = `${rows.length} shown${open}`;
  if (!rows.length) emptyRow(body, q.size > 1 ? "no episode matches these filters" : "no episodes yet: record one on the drive page");
  return rows;
}

const checked = () => [...document.querySelectorAll(".pick:checked")].map((c) => Number(c.value));

async function bulk(action) {
  const ids = checked();
  if (!ids.length) { tableSay("check episodes in the first column first"); return; }
  try {
    const r = await postJSON("/api/episodes/bulk", { ids, action, value: $("bulk-value").value || null });
    tableSay(`${action}: ${r.changed} of ${ids.length} episodes changed`);
    loadTable();
  } catch (err) { tableSay(err.message); }
}

async function exportAs(format) {
  const ids = checked();
  try {
    const r = await postJSON("/api/export", { format, ids: ids.length ? ids : null });
    tableSay(`exported ${r.episodes} episodes, ${r.frames} frames to ${r.path}`);
  } catch (err) { tableSay(err.message); }
}

// -- one episode -----------------------------------------------------------------------------------

async function openEpisode(r) {
  episode = r;
  expert = null;
  $("accept-expert").disabled = true;
  sel = null; anchor = null; cursor = 0;
  say("");
  $("ep-title").textContent = `${r.id} · ${r.world} · ${r.frames} frames`;
  try { geometry = await getJSON(`/api/worlds/${encodeURIComponent(r.world)}/geometry`); } catch { geometry = null; }
  await reloadTracks();
  $("empty").hidden = true; $("editor").hidden = false;
  $("episodes-panel").open = false;
  showLegend(r.control_period_s);
  $("scrub").max = Math.max(0, tracks.index.length - 1);
  history.replaceState(null, "", `/label?episode=${r.id}`);
  setCursor(0);
  loadTable();
  $("timeline").focus();
}

function showLegend(period) {
  const line = (title) => { const d = el("div", "", "label-legend"); d.appendChild(el("b", title)); return d; };
  const item = (box, color, text) => {
    const s = el("span", text, "key"), sw = el("i", "", "swatch");
    sw.style.background = color; s.prepend(sw); box.appendChild(s);
  };
  const labels = line("Labels"), marks = line("Timeline");
  for (const c of ["-20", "0", "30"]) item(labels, COLORS[c], named(Number(c)));
  labels.appendChild(el("span", `: the robot's heading change in degrees per ${period} s control step`, "meaning"));
  item(marks, "#000", "excluded (shaded)");
  item(marks, MISMATCH, "expert disagrees");
  for (const [k, color] of Object.entries(FAILURE_COLORS)) item(marks, color, FAILURE_NAMES[k]);
  $("legend").replaceChildren(labels, marks);
}

async function reloadTracks() {
  tracks = await getJSON(`/api/episodes/${episode.id}/tracks`);
  const edits = await getJSON(`/api/episodes/${episode.id}/edits`);
  const body = $("edits"); body.innerHTML = "";
  for (const e of edits.slice().reverse()) {
    const state = e.dropped ? "dropped" : (e.undone ? "undone" : "");
    body.appendChild(row([e.id, e.kind, `${e.start}–${e.end}`, JSON.stringify(e.value), e.author || "", new Date(e.created_at).toLocaleTimeString(), state]));
  }
  if (!edits.length) body.appendChild(row(["", "no edits yet: the recorded labels are in force"]));
  redraw();
}

function redraw() {
  if (!tracks || $("editor").hidden) return;
  drawTimeline({ tracks, expert, cursor, sel });
  $("selection").textContent = sel ? `selected ${sel[0]}–${sel[1]} (${sel[1] - sel[0] + 1} frames)` : "no selection";
  $("cursor").textContent = `frame ${tracks.index[cursor]} · ${tracks.t[cursor].toFixed(1)} s · label ${labelOf(cursor)}`;
}

function setCursor(i) {
  cursor = Math.max(0, Math.min(tracks.index.length - 1, i));
  $("scrub").value = cursor;
  const idx = tracks.index[cursor];
  $("img-depth").src = `/api/episodes/${episode.id}/frames/${idx}/depth.jpg`;
  redraw();
  drawMap(geometry, tracks, cursor);
  loadGrid(idx);
}

async function loadGrid(idx) {
  const want = `${episode.id}/${idx}`;
  loadGrid.want = want;
  const g = await getJSON(`/api/episodes/${episode.id}/grid/${idx}`);
  if (loadGrid.want !== want) return;  // the cursor moved on
  const img = new Image();
  img.onload = () => { if (loadGrid.want === want) drawColour(img, g.guide_cells); };
  img.src = `/api/episodes/${episode.id}/frames/${idx}/rgb.jpg`;
  const means = g.grid.filter((_, i) => i % 2 === 0), vars = g.grid.filter((_, i) => i % 2 === 1);
  heat("grid-mean", means, 0, 1);
  heat("grid-var", vars, 0, Math.max(...vars, 1e-3));
  if (g.reconstruction) {
    heat("grid-recon", g.reconstruction.filter((_, i) => i % 2 === 0), 0, 1);
    $("recon-label").textContent = `reconstruction by ${g.autoencoder}`;
  }
}

/** The user moved the cursor or the selection: the last action's message no longer applies. */
function moveTo(i, selection) {
  sel = selection;
  say("");
  setCursor(i);
}

// -- editing -----------------------------------------------------------------------------------------

async function edit(kind, extra = {}) {
  const range = sel || [cursor, cursor];
  const start = tracks.index[range[0]], end = tracks.index[range[1]];
  try {
    const e = await postJSON(`/api/episodes/${episode.id}/edits`, { kind, start, end, author: $("author").value || null, ...extra });
    await reloadTracks();
    report(describe(e));
  } catch (err) { say(err.message); }
}

async function undoRedo(which) {
  try {
    const e = await postJSON(`/api/episodes/${episode.id}/${which}`);
    await reloadTracks();
    report(`${which === "undo" ? "undone" : "redone"}: ${describe(e)}`);
  } catch (err) { say(err.message); }
}

async function acceptExpert() {
  if (!expert || !sel) { say("compare with the expert and select a range first"); return; }
  // Consecutive runs of one expert command become one edit each.
  let i = sel[0], n = 0;
  try {
    while (i <= sel[1]) {
      let j = i;
      while (j + 1 <= sel[1] && expert[j + 1] === expert[i]) j++;
      await postJSON(`/api/episodes/${episode.id}/edits`, { kind: "command", start: tracks.index[i], end: tracks.index[j], command: expert[i], author: $("author").value || "expert-suggestion" });
      i = j + 1; n++;
    }
  } catch (err) { say(err.message); }
  await reloadTracks();
  report(`expert labels accepted for ${frames(tracks.index[sel[0]], tracks.index[sel[1]])} (${n} edits)`);
}

function onKey(e) {
  if (!tracks || $("editor").hidden || typing(e.target)) return;
  const k = e.key;
  if ((e.ctrlKey || e.metaKey) && (k === "z" || k === "Z")) { e.preventDefault(); undoRedo(e.shiftKey ? "redo" : "undo"); return; }
  if ((e.ctrlKey || e.metaKey) && (k === "y" || k === "Y")) { e.preventDefault(); undoRedo("redo"); return; }
  if (e.shiftKey && (k === "ArrowLeft" || k === "ArrowRight")) {
    e.preventDefault();
    if (anchor === null) anchor = cursor;
    const i = Math.max(0, Math.min(tracks.index.length - 1, cursor + (k === "ArrowRight" ? 1 : -1)));
    moveTo(i, [Math.min(anchor, i), Math.max(anchor, i)]);
    return;
  }
  const command = { "1": 30, "2": 0, "3": -20, ArrowLeft: 30, ArrowDown: 0, ArrowRight: -20 }[k];
  if (command !== undefined && (sel || !k.startsWith("Arrow"))) { e.preventDefault(); edit("command", { command }); return; }
  if (k === "ArrowLeft" || k === "ArrowRight") { e.preventDefault(); anchor = null; moveTo(cursor + (k === "ArrowRight" ? 1 : -1), null); return; }
  if (k === "x" || k === "X") edit("exclude");
  else if (k === "i" || k === "I") edit("include");
  else if (k === "t" || k === "T") { if (sel) edit("trim"); else say("select the frames to keep first"); }
  else if (k === "g" || k === "G") { if ($("seg-tag").value) edit("tag", { tag: $("seg-tag").value }); else $("seg-tag").focus(); }
  else if (k === " ") { e.preventDefault(); togglePlay(); }
  else if (k === "Escape") { anchor = null; moveTo(cursor, null); }
}

function togglePlay() {
  if (playing) { clearInterval(playing); playing = null; $("play").textContent = "Play"; return; }
  $("play").textContent = "Pause";
  playing = setInterval(() => {
    if (cursor >= tracks.index.length - 1) { togglePlay(); return; }
    setCursor(cursor + 1);
  }, 1000 * episode.control_period_s / Number($("speed").value));
}

// -- wiring ------------------------------------------------------------------------------------------

let dragging = false;
$("timeline").addEventListener("mousedown", (e) => {
  const i = frameAt(e.offsetX, tracks.index.length);
  if (e.shiftKey && anchor !== null) { moveTo(i, [Math.min(anchor, i), Math.max(anchor, i)]); return; }
  dragging = true; anchor = i; moveTo(i, null);
});
$("timeline").addEventListener("mousemove", (e) => {
  if (!dragging) return;
  const i = frameAt(e.offsetX, tracks.index.length);
  moveTo(i, i === anchor ? null : [Math.min(anchor, i), Math.max(anchor, i)]);
});
window.addEventListener("mouseup", () => { dragging = false; });
window.addEventListener("keydown", onKey);
window.addEventListener("resize", redraw);
$("scrub").addEventListener("input", (e) => moveTo(Number(e.target.value), sel));
$("play").addEventListener("click", togglePlay);
$("undo").addEventListener("click", () => undoRedo("undo"));
$("redo").addEventListener("click", () => undoRedo("redo"));
$("compare").addEventListener("click", async () => {
  try {
    expert = (await getJSON(`/api/episodes/${episode.id}/expert`)).command;
    $("accept-expert").disabled = false; redraw();
    const differ = expert.filter((c, i) => c !== tracks.command[i]).length;
    report(`the expert disagrees on ${differ} of ${expert.length} frames (red on the expert track)`);
  } catch (err) { say(err.message); }
});
$("accept-expert").addEventListener("click", acceptExpert);
$("replay").addEventListener("click", async () => {
  try {
    const r = await postJSON(`/api/episodes/${episode.id}/replay`);
    say(`replaying episode ${r.episode_id} (${Math.round(r.seconds)} s) in the 3D view of the drive page`);
    window.open("/", "rdlnav-drive");
  } catch (err) { say(err.message); }
});
for (const b of document.querySelectorAll("[data-bulk]")) b.addEventListener("click", () => bulk(b.dataset.bulk));
$("export-lerobot").addEventListener("click", () => exportAs("lerobot"));
$("export-hdf5").addEventListener("click", () => exportAs("hdf5"));
for (const id of ["f-world", "f-tag", "f-split", "f-status", "f-deleted"]) $(id).addEventListener("change", loadTable);
for (const th of document.querySelectorAll("th[data-sort]")) th.addEventListener("click", () => { sort = sort === th.dataset.sort ? `-${th.dataset.sort}` : th.dataset.sort; loadTable(); });

mountNav();
loadTable().then(async (shown) => {
  const want = new URLSearchParams(location.search).get("episode");
  if (!want) return;
  const found = shown.find((r) => String(r.id) === want) || (await getJSON("/api/episodes/table")).find((r) => String(r.id) === want);
  if (found) openEpisode(found);
  else tableSay(`episode ${want} is not in the table: pick another`);
}).catch((err) => tableSay(err.message));
