// The labeler: episode table, timeline with tracks, scrubber, images, map, keyboard labeling.

import { $, el, row, say, typing } from "/static/lib/dom.js";
import { getJSON, postJSON } from "/static/lib/http.js";
import { mountNav } from "/static/lib/nav.js";

const COLORS = { "-20": "#4fc3f7", "0": "#9e9e9e", "30": "#ff8a65" };
let sort = "-id";
let episode = null;   // the episode row
let tracks = null;    // GET /tracks
let expert = null;    // expert commands, when compared
let cursor = 0;
let sel = null;       // [start, end]
let anchor = null;
let playing = null;
let geometry = null;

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
    const cb = el("input"); cb.type = "checkbox"; cb.className = "pick"; cb.value = r.id;
    const td0 = el("td"); td0.appendChild(cb); tr.prepend(td0);
    tr.addEventListener("click", (e) => { if (e.target.className !== "pick") openEpisode(r); });
    body.appendChild(tr);
  }
}

async function bulk(action) {
  const ids = [...document.querySelectorAll(".pick:checked")].map((c) => Number(c.value));
  if (!ids.length) { say("select episodes with the checkboxes first"); return; }
  try {
    await postJSON("/api/episodes/bulk", { ids, action, value: $("bulk-value").value || null });
    loadTable();
  } catch (err) { say(err.message); }
}

async function exportAs(format) {
  const ids = [...document.querySelectorAll(".pick:checked")].map((c) => Number(c.value));
  try {
    const r = await postJSON("/api/export", { format, ids: ids.length ? ids : null });
    say(`exported ${r.episodes} episodes, ${r.frames} frames to ${r.path}`);
  } catch (err) { say(err.message); }
}

// -- one episode -----------------------------------------------------------------------------------

async function openEpisode(row) {
  episode = row;
  $("view").hidden = $("view2").hidden = false;
  $("ep-title").textContent = `${row.id} · ${row.world} · ${row.frames} frames`;
  expert = null;
  $("accept-expert").disabled = true;
  sel = null; anchor = null; cursor = 0;
  await reloadTracks();
  $("scrub").max = Math.max(0, tracks.index.length - 1);
  try { geometry = await getJSON(`/api/worlds/${row.world}/geometry`); } catch { geometry = null; }
  setCursor(0);
  loadTable();
  $("timeline").focus();
}

async function reloadTracks() {
  tracks = await getJSON(`/api/episodes/${episode.id}/tracks`);
  const edits = await getJSON(`/api/episodes/${episode.id}/edits`);
  const body = $("edits"); body.innerHTML = "";
  for (const e of edits.slice().reverse()) {
    const state = e.dropped ? "dropped" : (e.undone ? "undone" : "");
    body.appendChild(row([e.id, e.kind, `${e.start}–${e.end}`, JSON.stringify(e.value), e.author || "", new Date(e.created_at).toLocaleTimeString(), state]));
  }
  drawTimeline();
}

function x2i(x) {
  const c = $("timeline");
  const n = tracks.index.length;
  return Math.max(0, Math.min(n - 1, Math.floor((x / c.clientWidth) * n)));
}

function drawTimeline() {
  const c = $("timeline"), ctx = c.getContext("2d");
  const w = c.width, h = c.height, n = tracks.index.length;
  const bw = w / Math.max(n, 1);
  ctx.clearRect(0, 0, w, h);
  const lane = (y, hh, i, color) => { ctx.fillStyle = color; ctx.fillRect(i * bw, y, Math.max(bw, 1), hh); };
  for (let i = 0; i < n; i++) {
    lane(0, 30, i, COLORS[String(tracks.recorded[i])] || "#555");           // recorded
    lane(34, 30, i, COLORS[String(tracks.command[i])] || "#555");           // effective
    if (expert) lane(68, 20, i, expert[i] === tracks.command[i] ? (COLORS[String(expert[i])] || "#555") : "#ff1744");
    if (!tracks.included[i]) { ctx.fillStyle = "rgba(0,0,0,0.65)"; ctx.fillRect(i * bw, 0, Math.max(bw, 1), 92); }
    for (const [k, color] of [["falling", "#ff1744"], ["too_near_wall", "#ffea00"], ["too_far_wall", "#7c4dff"], ["lost_trajectory", "#00e676"]]) {
      if (tracks[k][i]) lane(96 + ["falling", "too_near_wall", "too_far_wall", "lost_trajectory"].indexOf(k) * 6, 5, i, color);
    }
  }
  const plot = (key, y0, hh, scale, color) => {
    ctx.strokeStyle = color; ctx.beginPath();
    for (let i = 0; i < n; i++) { const y = y0 + hh / 2 - (tracks[key][i] / scale) * (hh / 2); i ? ctx.lineTo(i * bw, y) : ctx.moveTo(0, y); }
    ctx.stroke();
  };
  plot("roll_deg", 124, 40, 30, "#80cbc4");
  plot("pitch_deg", 124, 40, 30, "#ce93d8");
  plot("wall_distance_m", 168, 40, 3, "#fff59d");
  for (const t of tracks.segment_tags) { ctx.fillStyle = "rgba(120,200,255,0.35)"; ctx.fillRect(t.start * bw, 88, (t.end - t.start + 1) * bw, 6); }
  if (sel) { ctx.fillStyle = "rgba(255,255,255,0.18)"; ctx.fillRect(sel[0] * bw, 0, (sel[1] - sel[0] + 1) * bw, h); }
  ctx.fillStyle = "#ffd54f"; ctx.fillRect(cursor * bw, 0, Math.max(2, bw), h);
  ctx.fillStyle = "#aaa"; ctx.font = "11px sans-serif";
  ctx.fillText("recorded", 4, 12); ctx.fillText("effective", 4, 46); if (expert) ctx.fillText("expert", 4, 80);
  ctx.fillText("failures", 4, 104); ctx.fillText("roll / pitch", 4, 136); ctx.fillText("wall distance", 4, 180);
  $("selection").textContent = sel ? `selected ${sel[0]}–${sel[1]} (${sel[1] - sel[0] + 1} frames)` : "no selection";
}

function setCursor(i) {
  cursor = Math.max(0, Math.min(tracks.index.length - 1, i));
  $("scrub").value = cursor;
  const idx = tracks.index[cursor];
  $("cursor").textContent = `frame ${idx}, t ${tracks.t[cursor].toFixed(1)} s, command ${tracks.command[cursor]}`;
  $("img-depth").src = `/api/episodes/${episode.id}/frames/${idx}/depth.jpg`;
  drawTimeline();
  drawMap();
  loadGrid(idx);
}

function heat(canvasId, values, lo, hi) {
  const c = $(canvasId), ctx = c.getContext("2d");
  const cw = c.width / 8, ch = c.height / 6;
  for (let r = 0; r < 6; r++) for (let col = 0; col < 8; col++) {
    const v = Math.max(0, Math.min(1, (values[r * 8 + col] - lo) / (hi - lo || 1)));
    ctx.fillStyle = `rgb(${Math.round(255 * (1 - v))}, ${Math.round(80 + 100 * (1 - Math.abs(v - 0.5) * 2))}, ${Math.round(255 * v)})`;
    ctx.fillRect(col * cw, r * ch, cw - 1, ch - 1);
  }
}

async function loadGrid(idx) {
  const want = `${episode.id}/${idx}`;
  loadGrid.want = want;
  const g = await getJSON(`/api/episodes/${episode.id}/grid/${idx}`);
  if (loadGrid.want !== want) return;  // the cursor moved on
  const img = new Image();
  img.onload = () => {
    if (loadGrid.want !== want) return;
    const ctx = $("img-rgb").getContext("2d");
    ctx.drawImage(img, 0, 0);
    ctx.strokeStyle = "rgba(255,255,255,0.45)";
    for (let r = 0; r < 6; r++) for (let c = 0; c < 8; c++) {
      if (g.guide_cells[r][c]) { ctx.fillStyle = "rgba(255,215,0,0.35)"; ctx.fillRect(c * 40, r * 40, 40, 40); }
      ctx.strokeRect(c * 40 + 0.5, r * 40 + 0.5, 40, 40);
    }
  };
  img.src = `/api/episodes/${episode.id}/frames/${idx}/rgb.jpg`;
  const means = g.grid.filter((_, i) => i % 2 === 0), vars = g.grid.filter((_, i) => i % 2 === 1);
  heat("grid-mean", means, 0, 1);
  heat("grid-var", vars, 0, Math.max(...vars, 1e-3));
  if (g.reconstruction) {
    heat("grid-recon", g.reconstruction.filter((_, i) => i % 2 === 0), 0, 1);
    $("recon-label").textContent = `reconstruction by ${g.autoencoder}`;
  }
}

function drawMap() {
  const c = $("map"), ctx = c.getContext("2d");
  ctx.fillStyle = "#111"; ctx.fillRect(0, 0, c.width, c.height);
  if (!geometry) return;
  const [x0, x1, y0, y1] = geometry.extent;
  const s = Math.min(c.width / (x1 - x0), c.height / (y1 - y0));
  const P = (x, y) => [(x - x0) * s, c.height - (y - y0) * s];
  ctx.strokeStyle = "#9e9e9e"; ctx.lineWidth = 2; ctx.beginPath();
  geometry.route.forEach(([x, y], i) => { const [px, py] = P(x, y); i ? ctx.lineTo(px, py) : ctx.moveTo(px, py); });
  ctx.closePath(); ctx.stroke();
  for (const [list, color] of [[geometry.pits, "#e53935"], [geometry.holes, "#fb8c00"]]) {
    ctx.fillStyle = color;
    for (const p of list) { const [px, py] = P(p.x, p.y); ctx.beginPath(); ctx.arc(px, py, Math.max(1.5, p.radius * s), 0, 7); ctx.fill(); }
  }
  ctx.strokeStyle = "#42a5f5"; ctx.lineWidth = 1.5; ctx.beginPath();
  tracks.x.forEach((x, i) => { const [px, py] = P(x, tracks.y[i]); (i && !tracks.reset[i]) ? ctx.lineTo(px, py) : ctx.moveTo(px, py); });
  ctx.stroke();
  const [cx, cy] = P(tracks.x[cursor], tracks.y[cursor]);
  ctx.fillStyle = "#ffd54f"; ctx.beginPath(); ctx.arc(cx, cy, 4, 0, 7); ctx.fill();
}

// -- editing -----------------------------------------------------------------------------------------

async function edit(kind, extra = {}) {
  const range = sel || [cursor, cursor];
  const start = tracks.index[range[0]], end = tracks.index[range[1]];
  try {
    await postJSON(`/api/episodes/${episode.id}/edits`, { kind, start, end, author: $("author").value || null, ...extra });
    await reloadTracks();
    say(`${kind} ${start}–${end}`);
  } catch (err) { say(err.message); }
}

async function undoRedo(which) {
  try { const e = await postJSON(`/api/episodes/${episode.id}/${which}`); say(`${which}: ${e.kind} ${e.start}–${e.end}`); await reloadTracks(); }
  catch (err) { say(err.message); }
}

async function acceptExpert() {
  if (!expert || !sel) { say("compare with the expert and select a range first"); return; }
  // Consecutive runs of one expert command become one edit each.
  let i = sel[0];
  while (i <= sel[1]) {
    let j = i;
    while (j + 1 <= sel[1] && expert[j + 1] === expert[i]) j++;
    await postJSON(`/api/episodes/${episode.id}/edits`, { kind: "command", start: tracks.index[i], end: tracks.index[j], command: expert[i], author: $("author").value || "expert-suggestion" });
    i = j + 1;
  }
  await reloadTracks();
  say("expert labels accepted for the selection");
}

function onKey(e) {
  if (!tracks || typing(e.target)) return;
  const k = e.key;
  if ((e.ctrlKey || e.metaKey) && (k === "z" || k === "Z")) { e.preventDefault(); undoRedo(e.shiftKey ? "redo" : "undo"); return; }
  if ((e.ctrlKey || e.metaKey) && (k === "y" || k === "Y")) { e.preventDefault(); undoRedo("redo"); return; }
  if (e.shiftKey && (k === "ArrowLeft" || k === "ArrowRight")) {
    e.preventDefault();
    if (anchor === null) anchor = cursor;
    setCursor(cursor + (k === "ArrowRight" ? 1 : -1));
    sel = [Math.min(anchor, cursor), Math.max(anchor, cursor)];
    drawTimeline();
    return;
  }
  const command = { "1": 30, "2": 0, "3": -20, ArrowLeft: 30, ArrowDown: 0, ArrowRight: -20 }[k];
  if (command !== undefined && (sel || !k.startsWith("Arrow"))) { e.preventDefault(); edit("command", { command }); return; }
  if (k === "ArrowLeft" || k === "ArrowRight") { e.preventDefault(); anchor = null; sel = null; setCursor(cursor + (k === "ArrowRight" ? 1 : -1)); return; }
  if (k === "x" || k === "X") edit("exclude");
  else if (k === "i" || k === "I") edit("include");
  else if (k === "t" || k === "T") { if (sel) edit("trim"); else say("select the frames to keep first"); }
  else if (k === "g" || k === "G") { if ($("seg-tag").value) edit("tag", { tag: $("seg-tag").value }); else $("seg-tag").focus(); }
  else if (k === " ") { e.preventDefault(); togglePlay(); }
}

function togglePlay() {
  if (playing) { clearInterval(playing); playing = null; $("play").textContent = "Play"; return; }
  $("play").textContent = "Pause";
  playing = setInterval(() => {
    if (cursor >= tracks.index.length - 1) { togglePlay(); return; }
    setCursor(cursor + 1);
  }, 400 / Number($("speed").value));
}

// -- wiring ------------------------------------------------------------------------------------------

let dragging = false;
$("timeline").addEventListener("mousedown", (e) => {
  const i = x2i(e.offsetX);
  if (e.shiftKey && anchor !== null) { sel = [Math.min(anchor, i), Math.max(anchor, i)]; setCursor(i); return; }
  dragging = true; anchor = i; sel = null; setCursor(i);
});
$("timeline").addEventListener("mousemove", (e) => {
  if (!dragging) return;
  const i = x2i(e.offsetX);
  sel = i === anchor ? null : [Math.min(anchor, i), Math.max(anchor, i)];
  setCursor(i);
});
window.addEventListener("mouseup", () => { dragging = false; });
window.addEventListener("keydown", onKey);
$("scrub").addEventListener("input", (e) => setCursor(Number(e.target.value)));
$("play").addEventListener("click", togglePlay);
$("undo").addEventListener("click", () => undoRedo("undo"));
$("redo").addEventListener("click", () => undoRedo("redo"));
$("compare").addEventListener("click", async () => {
  try { expert = (await getJSON(`/api/episodes/${episode.id}/expert`)).command; $("accept-expert").disabled = false; drawTimeline(); }
  catch (err) { say(err.message); }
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
loadTable().then(async () => {
  const want = new URLSearchParams(location.search).get("episode");
  if (want) {
    const rows = await getJSON("/api/episodes/table");
    const row = rows.find((r) => String(r.id) === want);
    if (row) openEpisode(row);
  }
});
