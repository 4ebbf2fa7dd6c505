// The labeler's drawings: the timeline's tracks, the top-down map, the depth-grid heatmaps and
// the colour image with its grid.

import { $ } from "/static/lib/dom.js";

/** Each command's colour on the timeline and in the legend, keyed by the command. */
export const COLORS = { "-20": "#4fc3f7", "0": "#9e9e9e", "30": "#ff8a65" };
/** Each failure's colour on the timeline's failure lanes. */
export const FAILURE_COLORS = {
  falling: "#ff1744", too_near_wall: "#ffea00", too_far_wall: "#7c4dff", lost_trajectory: "#00e676",
};
export const MISMATCH = "#ff1744";  // an expert command that differs from the effective label
const EXCLUDED = "rgba(0,0,0,0.65)";
const HEIGHT = 150;  // the timeline's height in CSS pixels; its width follows the page

// Lanes, top to bottom: [track, y, height] in CSS pixels.
const LANES = {
  recorded: [0, 20], effective: [22, 20], expert: [44, 12], tags: [58, 5],
  falling: [66, 5], too_near_wall: [72, 5], too_far_wall: [78, 5], lost_trajectory: [84, 5],
  attitude: [92, 28], wall: [122, 28],
};

/** Size the canvas's pixels to its box (sharp at any width and pixel ratio); its context. */
function fit(canvas) {
  const ratio = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(canvas.clientWidth * ratio));
  const h = Math.round(HEIGHT * ratio);
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const ctx = canvas.getContext("2d");
  ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
  return [ctx, canvas.clientWidth];
}

/** Draw the tracks of `view` ({tracks, expert, cursor, sel}) on the #timeline canvas. */
export function drawTimeline({ tracks, expert, cursor, sel }) {
  const [ctx, w] = fit($("timeline"));
  const n = tracks.index.length, bw = w / Math.max(n, 1);
  ctx.clearRect(0, 0, w, HEIGHT);
  const lane = (name, i, color) => {
    const [y, h] = LANES[name];
    ctx.fillStyle = color; ctx.fillRect(i * bw, y, Math.max(bw, 1), h);
  };
  for (let i = 0; i < n; i++) {
    lane("recorded", i, COLORS[String(tracks.recorded[i])] || "#555");
    lane("effective", i, COLORS[String(tracks.command[i])] || "#555");
    if (expert) lane("expert", i, expert[i] === tracks.command[i] ? (COLORS[String(expert[i])] || "#555") : MISMATCH);
    if (!tracks.included[i]) { ctx.fillStyle = EXCLUDED; ctx.fillRect(i * bw, 0, Math.max(bw, 1), 56); }
    for (const [k, color] of Object.entries(FAILURE_COLORS)) if (tracks[k][i]) lane(k, i, color);
  }
  for (const t of tracks.segment_tags) {
    const [y, h] = LANES.tags;
    ctx.fillStyle = "rgba(120,200,255,0.8)"; ctx.fillRect(t.start * bw, y, (t.end - t.start + 1) * bw, h);
  }
  plot(ctx, tracks.roll_deg, LANES.attitude, 30, bw, "#80cbc4");
  plot(ctx, tracks.pitch_deg, LANES.attitude, 30, bw, "#ce93d8");
  plot(ctx, tracks.wall_distance_m, LANES.wall, 3, bw, "#fff59d");
  if (sel) { ctx.fillStyle = "rgba(255,255,255,0.18)"; ctx.fillRect(sel[0] * bw, 0, (sel[1] - sel[0] + 1) * bw, HEIGHT); }
  ctx.fillStyle = "#ffd54f"; ctx.fillRect(cursor * bw, 0, Math.max(2, bw), HEIGHT);
  names(ctx, Boolean(expert));
}

function plot(ctx, values, [y0, hh], scale, bw, color) {
  ctx.strokeStyle = color; ctx.lineWidth = 1; ctx.beginPath();
  values.forEach((v, i) => { const y = y0 + hh / 2 - (v / scale) * (hh / 2); i ? ctx.lineTo(i * bw, y) : ctx.moveTo(0, y); });
  ctx.stroke();
}

function names(ctx, withExpert) {
  ctx.font = "10px sans-serif"; ctx.textBaseline = "top";
  const text = [["recorded", 5], ["effective", 27], ["failures", 67], ["roll / pitch", 94], ["wall distance", 124]];
  if (withExpert) text.push(["expert", 45]);
  for (const [t, y] of text) {
    ctx.fillStyle = "rgba(0,0,0,0.55)"; ctx.fillRect(2, y - 1, ctx.measureText(t).width + 6, 12);
    ctx.fillStyle = "#ddd"; ctx.fillText(t, 5, y);
  }
}

/** The frame position under x CSS pixels from the timeline's left edge. */
export function frameAt(x, n) {
  return Math.max(0, Math.min(n - 1, Math.floor((x / $("timeline").clientWidth) * n)));
}

/** The top-down map: route, pits, holes, the path driven and the cursor. */
export function drawMap(geometry, tracks, cursor) {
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
  ctx.fillStyle = "#ffd54f"; ctx.beginPath(); ctx.arc(cx, cy, 5, 0, 7); ctx.fill();
}

/** A 6×8 heatmap of `values` scaled from lo to hi on the canvas `canvasId`. */
export function heat(canvasId, values, lo, hi) {
  const c = $(canvasId), ctx = c.getContext("2d");
  const cw = c.width / 8, ch = c.height / 6;
  for (let r = 0; r < 6; r++) for (let col = 0; col < 8; col++) {
    const v = Math.max(0, Math.min(1, (values[r * 8 + col] - lo) / (hi - lo || 1)));
    ctx.fillStyle = `rgb(${Math.round(255 * (1 - v))}, ${Math.round(80 + 100 * (1 - Math.abs(v - 0.5) * 2))}, ${Math.round(255 * v)})`;
    ctx.fillRect(col * cw, r * ch, cw - 1, ch - 1);
  }
}

/** The colour image on #img-rgb with the 6×8 grid and the cells where the guideline was seen. */
export function drawColour(img, guideCells) {
  const ctx = $("img-rgb").getContext("2d");
  ctx.drawImage(img, 0, 0);
  ctx.strokeStyle = "rgba(255,255,255,0.45)";
  for (let r = 0; r < 6; r++) for (let c = 0; c < 8; c++) {
    if (guideCells[r][c]) { ctx.fillStyle = "rgba(255,215,0,0.35)"; ctx.fillRect(c * 40, r * 40, 40, 40); }
    ctx.strokeRect(c * 40 + 0.5, r * 40 + 0.5, 40, 40);
  }
}
