// A model's card in a dialog: the shipped models' own card (Markdown), else a summary of the
// model's record (data, seed, how it was trained, its validation numbers).
import { el } from "/static/lib/dom.js";
import { getJSON } from "/static/lib/http.js";

/** Open the card of model `id` in a modal dialog. */
export async function openCard(id) {
  const dialog = cardDialog();
  const body = dialog.querySelector(".card-body");
  body.replaceChildren(el("p", "loading…"));
  dialog.showModal();
  try {
    const m = await getJSON(`/api/models/${encodeURIComponent(id)}`);
    body.replaceChildren(...markdown(m.card || summary(m)));
  } catch (err) {
    body.replaceChildren(el("p", err.message));
  }
}

/** A "shipped" badge for a model that comes with rdlnav. */
export function shippedBadge() {
  const b = el("span", "shipped", "badge");
  b.title = "comes with rdlnav (models/shipped/), trained by a full `rdlnav reproduce`";
  return b;
}

function cardDialog() {
  let d = document.getElementById("model-card");
  if (d) return d;
  d = el("dialog"); d.id = "model-card"; d.className = "model-card";
  const close = el("button", "×", "card-close"); close.setAttribute("aria-label", "close");
  close.addEventListener("click", () => d.close());
  d.addEventListener("click", (e) => { if (e.target === d) d.close(); });  // a click outside it
  d.append(close, el("div", undefined, "card-body"));
  document.body.appendChild(d);
  return d;
}

function summary(m) {
  const c = m.config || {}, mm = m.metrics || {}, ds = m.dataset || {};
  const lines = [`# ${m.kind} ${m.id}`, "", `Trained here on ${m.created_at.slice(0, 16).replace("T", " ")} (no card: not a shipped model).`, ""];
  if (c.seed !== undefined) lines.push(`- Seed: ${c.seed}`);
  if (ds.episodes !== undefined) lines.push(`- Episodes: ${ds.episodes || "all"}`);
  if (mm.train_frames !== undefined) lines.push(`- Training: ${mm.train_frames} frames in ${mm.train_episodes} episodes; validation ${mm.val_frames} frames in ${mm.val_episodes} episodes`);
  if (mm.val_mse !== undefined && mm.val_mse !== null) lines.push(`- Validation: MSE ${mm.val_mse.toFixed(1)} deg^2, command accuracy ${Math.round(100 * mm.val_command_accuracy)}%`);
  if (mm.val_reconstruction_mse !== undefined) lines.push(`- Validation reconstruction error: ${mm.val_reconstruction_mse.toFixed(4)}`);
  if (m.autoencoder_id) lines.push(`- Autoencoder: ${m.autoencoder_id}`);
  lines.push("", "Evaluate it on the Evaluate page for its failure counts on the Test world.");
  return lines.join("\n");
}

// -- a small Markdown subset: headings, lists, tables, paragraphs, `code` and **bold** ------

function markdown(text) {
  const out = [];
  let list = null, table = null, para = [];
  const flush = () => {
    if (para.length) out.push(inline("p", para.join(" ")));
    para = []; list = null; table = null;
  };
  for (const raw of text.split("\n")) {
    const line = raw.trim();
    if (!line) { flush(); continue; }
    const h = line.match(/^(#{1,3})\s+(.*)$/);
    if (h) { flush(); out.push(inline(`h${h[1].length + 1}`, h[2])); continue; }
    if (line.startsWith("- ")) {
      if (para.length) flush();
      if (!list) { list = el("ul"); out.push(list); }
      list.appendChild(inline("li", line.slice(2)));
      continue;
    }
    if (line.startsWith("|")) {
      if (para.length) flush();
      table = tableRow(table, line, out);
      continue;
    }
    if (list && raw.startsWith("  ")) { list.lastChild.append(" ", ...inline("span", line).childNodes); continue; }
    list = null; table = null;
    para.push(line);
  }
  flush();
  return out;
}

function tableRow(table, line, out) {
  const cells = line.replace(/^\||\|$/g, "").split("|").map((c) => c.trim());
  if (cells.every((c) => /^:?-+:?$/.test(c))) return table;  // the header's rule
  if (!table) { table = el("table", undefined, "episodes"); out.push(table); }
  const tr = el("tr");
  const tag = table.rows.length === 0 ? "th" : "td";
  for (const c of cells) tr.appendChild(inline(tag, c));
  table.appendChild(tr);
  return table;
}

function inline(tag, text) {
  const e = el(tag);
  for (const part of text.split(/(`[^`]+`|\*\*[^*]+\*\*)/)) {
    if (part.startsWith("`") && part.endsWith("`") && part.length > 1) e.appendChild(el("code", part.slice(1, -1)));
    else if (part.startsWith("**") && part.endsWith("**") && part.length > 3) e.appendChild(el("strong", part.slice(2, -2)));
    else if (part) e.appendChild(document.createTextNode(part));
  }
  return e;
}
