// The teleop page: live state and camera images over /ws, keys captured here and sent back.
// viser draws the 3D view in the iframe (same origin, proxied by the app), so keys typed while
// the 3D view has focus are captured as well.
import { openCard } from "/static/lib/card.js";
import { $, el, emptyRow, option, row, say, typing } from "/static/lib/dom.js";
import { getJSON, postJSON } from "/static/lib/http.js";
import { mountNav } from "/static/lib/nav.js";

const STEER = { ArrowLeft: "left", a: "left", A: "left", ArrowRight: "right", d: "right", D: "right" };
const ACTIONS = { ArrowUp: "start", w: "start", W: "start", " ": "pause", r: "reset", R: "reset",
  n: "next_start", N: "next_start", Enter: "record", Backspace: "discard" };

let ws = null;
let state = null;
let mySeat = false;
const held = new Set();
let lastRecording = undefined;

function send(msg) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(msg));
}

let lastError = null;

function connect() {
  ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  ws.onopen = () => { $("conn").textContent = ""; $("conn").className = "conn"; };
  ws.onclose = () => {
    $("conn").textContent = "disconnected, retrying…"; $("conn").className = "conn down";
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.type === "state") {
      onState(msg);
      if (msg.error && msg.error !== lastError) say(msg.error);  // e.g. a recording the disk refused
      lastError = msg.error;
    }
    else if (msg.type === "frame") onFrame(msg);
    else if (msg.type === "error") say(msg.error);
    else if (msg.type === "ok") onOk(msg);
  };
}

// -- keys --------------------------------------------------------------------------------------

function recordingFields() {
  return {
    operator: $("operator").value.trim() || null,
    notes: $("notes").value,
    tags: $("tags").value.split(",").map((t) => t.trim()).filter(Boolean),
  };
}

function action(name) {
  if (name === "discard") {
    if (!state || state.recording === null) { say("not recording: nothing to discard"); return; }
    if (!confirm(`Discard episode ${state.recording} and all its frames?`)) return;
    send({ type: "action", action: "discard", confirm: true });
  } else if (name === "record") {
    send({ type: "action", action: "record", ...recordingFields() });
  } else {
    send({ type: "action", action: name });
  }
  flash(name);
}

function flash(name) {
  const k = document.querySelector(`kbd[data-key="${name}"]`);
  if (!k) return;
  k.classList.add("lit");
  setTimeout(() => k.classList.remove("lit"), 200);
}

function onKeyDown(e) {
  if (typing(e.target)) return;
  const steer = STEER[e.key];
  const act = ACTIONS[e.key];
  if (!steer && !act) return;
  e.preventDefault();
  if (e.repeat) return;
  if (!$("intro").hidden) closeIntro();  // a driving key: the person has found the keys
  if (steer) {
    if (!held.has(steer)) { held.add(steer); send({ type: "key", key: steer, down: true }); }
    paintKeys();
  } else {
    action(act);
  }
}

function onKeyUp(e) {
  const steer = STEER[e.key];
  if (!steer) return;
  if (held.delete(steer)) send({ type: "key", key: steer, down: false });
  paintKeys();
}

function releaseAll() {
  for (const k of held) send({ type: "key", key: k, down: false });
  held.clear();
  paintKeys();
}

function listen(target) {
  target.addEventListener("keydown", onKeyDown);
  target.addEventListener("keyup", onKeyUp);
}

function paintKeys() {
  const server = new Set(state ? state.keys : []);
  for (const k of ["left", "right"]) {
    document.querySelector(`kbd[data-key="${k}"]`).classList.toggle("lit", held.has(k) || server.has(k));
  }
}

// -- state and images ----------------------------------------------------------------------------

function fmt(v, digits = 1) { return v === null || v === undefined ? "–" : Number(v).toFixed(digits); }

function onState(s) {
  state = s;
  mySeat = s.seat;
  $("hud-command").textContent = `${s.command > 0 ? "+" : ""}${fmt(s.command, 0)}°`;
  const replay = s.replay || null;
  $("hud-driver").textContent = replay ? `replay of episode ${replay.episode_id}` : s.driver;
  $("hud-driver").title = $("hud-driver").textContent;  // a long model id is cut short
  $("hud-speed").textContent = `${fmt(s.speed_mps, 2)} m/s`;
  $("hud-driving").textContent = replay ? `replaying frame ${replay.frame} of ${replay.frames}` : (s.driving ? "driving" : "paused");
  showReplay(replay, s);
  $("hud-yaw").textContent = `${fmt(s.pose.yaw, 1)}°`;
  $("hud-wall").textContent = `${fmt(s.wall_distance_m, 2)} m`;
  $("hud-recording").textContent = s.recording === null ? "off" : `● episode ${s.recording}`;
  $("hud-episode").textContent = s.recording === null ? `${s.steps} steps` : `${s.episode_frames} frames`;
  $("hud-period").textContent = `${fmt(s.control_period_s, 2)} s`;
  $("hud-rt").textContent = s.real_time_factor === null ? "–" : `${fmt(s.real_time_factor, 2)}×`;
  $("hud-takeover").textContent = s.driver.startsWith("model:") ? (s.takeover ? "you (hold a key)" : "model drives") : "–";
  $("hud-intervention").textContent = s.intervention === null ? "–" : `episode ${s.intervention}`;
  for (const td of document.querySelectorAll("#failures td")) {
    td.textContent = s.failures[td.dataset.k];
    td.classList.toggle("hot", s.flags && s.flags[td.dataset.k]);
  }
  const seat = $("seat");
  seat.textContent = s.seat ? "you drive" : (s.seat_holder ? `watching (tab ${s.seat_holder} drives)` : "watching (seat free)");
  seat.className = s.seat ? "seat driver" : "seat";
  $("take-seat").hidden = s.seat;
  for (const b of document.querySelectorAll("#drivers button[data-driver]")) b.classList.toggle("active", b.dataset.driver === s.driver);
  $("drive-model").classList.toggle("active", s.driver.startsWith("model:"));
  const rec = $("rec-button");
  rec.textContent = s.recording === null ? "Start recording (Enter)" : `Stop recording episode ${s.recording} (Enter)`;
  rec.classList.toggle("recording", s.recording !== null);
  const world = worldOption[s.world] || s.world;
  if ($("world").value !== world && document.activeElement !== $("world")) $("world").value = world;
  const recKey = `${s.recording}/${s.intervention}`;
  if (recKey !== lastRecording) { lastRecording = recKey; loadEpisodes(); }
  // The recording episode's row counts the frames recorded so far, as the HUD does; the
  // database holds only those its writer has committed (in batches).
  const live = s.recording === null ? null : document.querySelector(`#episodes tr[data-id="${s.recording}"] td:nth-child(5)`);
  if (live) live.textContent = s.episode_frames;
  paintKeys();
}

function drawGrid(ctx, cells) {
  const w = ctx.canvas.width, h = ctx.canvas.height, rows = cells.length, cols = cells[0].length;
  ctx.strokeStyle = "rgba(255,255,255,0.45)";
  ctx.lineWidth = 1;
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) {
      if (cells[r][c]) { ctx.fillStyle = "rgba(255,215,0,0.35)"; ctx.fillRect(c * w / cols, r * h / rows, w / cols, h / rows); }
      ctx.strokeRect(c * w / cols + 0.5, r * h / rows + 0.5, w / cols, h / rows);
    }
  }
}

function paint(canvasId, b64, cells) {
  const img = new Image();
  img.onload = () => {
    const ctx = $(canvasId).getContext("2d");
    ctx.drawImage(img, 0, 0);
    drawGrid(ctx, cells);
    load3d();
  };
  img.src = `data:image/jpeg;base64,${b64}`;
}

function onFrame(f) {
  paint("cam-rgb", f.rgb, f.cells);
  paint("cam-depth", f.depth, f.cells.map((row) => row.map(() => false)));
}

// -- replay --------------------------------------------------------------------------------------

function showReplay(replay, s) {
  $("replay-banner").hidden = !replay;
  if (!replay) return;
  $("replay-text").textContent = `Replaying episode ${replay.episode_id} · frame ${replay.frame} of ${replay.frames}`
    + ` · ${fmt(replay.t_s, 1)} of ${fmt(replay.seconds, 1)} s · ${fmt(s.speed_mps, 2)} m/s`;
}

function replayCell(e) {
  const td = el("td");
  if (e.status === "recording" || e.frames < 2) return td;
  const b = el("button", "▶", "replay");
  b.title = `replay episode ${e.id} in the 3D view`;
  b.addEventListener("click", async () => {
    b.blur();
    try { await postJSON(`/api/episodes/${e.id}/replay`); } catch (err) { say(err.message); }
  });
  td.appendChild(b);
  return td;
}

// -- first screen: what to do here -----------------------------------------------------------------

const INTRO_SEEN = "rdlnav.drive.intro-closed";

function remembered() {
  try { return localStorage.getItem(INTRO_SEEN) === "1"; } catch { return false; }
}

function closeIntro() {
  $("intro").hidden = true;
  try { localStorage.setItem(INTRO_SEEN, "1"); } catch { /* private mode: closed for this visit */ }
}

async function watch(driver, world = null) {
  closeIntro();
  document.activeElement.blur();  // so that Space pauses rather than clicks the button again
  if (world) say(`loading the ${world} world…`);
  const where = world ? ` on the ${world} world` : "";
  if (await post("/api/drive", world ? { driver, world } : { driver })) say(`${driver} drives${where}; press Space to pause`);
}

async function loadShowcase() {
  const b = $("watch-model");
  let show;
  try { show = await getJSON("/api/drive/showcase"); } catch (err) { b.title = err.message; return; }
  const world = show.world[0].toUpperCase() + show.world.slice(1);
  b.textContent = `Watch ${show.label}`;
  b.disabled = show.model === null;
  b.title = show.model === null ? show.missing : `model ${show.model.id}${show.model.shipped ? " (comes with rdlnav)" : ""}`;
  b.dataset.driver = show.model === null ? "" : `model:${show.model.id}`;
  b.dataset.world = show.world;
  $("watch-note").textContent = show.model === null ? show.missing
    : `Watch ${show.label}: the shipped ${show.label} drives on the ${world} world, a world it never trained on.`;
  if (show.model !== null) $("model-select").value = show.model.id;
  $("model-card-open").disabled = !$("model-select").value;
}

$("intro").hidden = remembered();
$("intro-close").addEventListener("click", closeIntro);
$("intro-drive").addEventListener("click", closeIntro);
$("intro-open").addEventListener("click", (e) => { $("intro").hidden = false; e.target.blur(); });
$("watch-expert").addEventListener("click", () => watch("expert"));
$("watch-model").addEventListener("click", (e) => { if (e.target.dataset.driver) watch(e.target.dataset.driver, e.target.dataset.world); });
$("replay-stop").addEventListener("click", (e) => { post("/api/control", { action: "pause" }); e.target.blur(); });

function onOk(msg) {
  if (msg.action === "record") say(typeof msg.result === "number" ? `recording episode ${msg.result}` : `saved episode ${msg.result.episode_id}: ${msg.result.frames} frames`);
  else if (msg.action === "discard") say(`discarded episode ${msg.result}`);
  else say("");
  if (msg.action === "record" || msg.action === "discard") loadEpisodes();
}

// -- REST pieces -------------------------------------------------------------------------------

async function loadEpisodes() {
  let rows;
  try { rows = await getJSON("/api/episodes?limit=50"); } catch { return; }
  $("episodes").innerHTML = "";
  for (const e of rows) {
    const tr = row([e.id, e.world, e.driver, e.operator || "", e.frames, e.status, (e.tags || []).join(", ")]);
    tr.dataset.id = e.id;
    tr.children[2].title = e.driver;  // a long model id is cut short
    tr.appendChild(replayCell(e));
    $("episodes").appendChild(tr);
  }
  if (!rows.length) emptyRow($("episodes"), "no episodes yet: press Enter to record one while you drive");
}

async function loadModels() {
  let models;
  try { models = await getJSON("/api/models"); } catch { models = []; }
  for (const m of models) {
    if (m.kind !== "autoencoder") $("model-select").appendChild(option(m.id, `${m.kind} ${m.id}${m.shipped ? " (shipped)" : ""}`));
  }
  await loadShowcase();  // after the options exist, so that the showcase model is selected
}

const worldOption = {};  // the name a world's state carries (gen-101) -> its option (gen:101)

/** The world selector: the worlds of worlds/, then the generated evaluation worlds. */
async function loadWorlds() {
  const generated = el("optgroup");
  generated.label = "generated";  // made from a seed, tuned on by nobody
  for (const w of await getJSON("/api/worlds/choices")) {
    const o = option(w.name);
    o.title = w.generated ? "a generated world: made from a seed, tuned on by nobody" : w.description;
    (w.generated ? generated : $("world")).appendChild(o);
    worldOption[w.world] = w.name;
  }
  if (generated.children.length) $("world").appendChild(generated);
}

async function post(path, body) {
  try { await postJSON(path, body); return true; } catch (err) { say(err.message); return false; }
}

$("world").addEventListener("change", async (e) => {
  const name = e.target.value;
  say(`loading world ${name}…`);
  if (await post("/api/world", { world: name })) say(`world ${name} loaded`);
  e.target.blur();
});
for (const b of document.querySelectorAll("#drivers button[data-driver]")) b.addEventListener("click", () => { post("/api/drive", { driver: b.dataset.driver }); b.blur(); });
$("drive-model").addEventListener("click", () => {
  const id = $("model-select").value;
  if (!id) { say("choose a model first (train one on the Train & models page)"); return; }
  post("/api/drive", { driver: `model:${id}` });
  $("drive-model").blur();
});
$("model-select").addEventListener("change", (e) => { e.target.blur(); $("model-card-open").disabled = !e.target.value; });
$("model-card-open").addEventListener("click", (e) => { e.target.blur(); if ($("model-select").value) openCard($("model-select").value); });
$("take-seat").addEventListener("click", () => send({ type: "seat", take: true }));
$("rec-form").addEventListener("submit", (e) => { e.preventDefault(); action("record"); document.activeElement.blur(); });

listen(window);
window.addEventListener("blur", () => { if (!document.hasFocus()) releaseAll(); });
// The 3D view's scripts are heavy and share this page's thread (same origin): they start once
// the cameras show their first picture, or after a second and a half without one.
function load3d() {
  const view = $("viser");
  if (!view.getAttribute("src")) view.src = view.dataset.src;
}
setTimeout(load3d, 1500);
$("viser").addEventListener("load", () => {
  try { listen($("viser").contentWindow); } catch (err) { console.warn("3D view keys unavailable", err); }
});
setInterval(() => send({ type: "ping", t: performance.now() }), 250);

mountNav();
connect();
loadWorlds();
loadModels();
loadEpisodes();
