// Small DOM helpers the pages share: look up, build, and report to the page's message line.

/** The element with this id. */
export const $ = (id) => document.getElementById(id);

/** A new element with optional text content and class name. */
export function el(tag, text, cls) {
  const e = document.createElement(tag);
  if (text !== undefined) e.textContent = text;
  if (cls) e.className = cls;
  return e;
}

/** A table row with one cell per value. */
export function row(values) {
  const tr = el("tr");
  for (const v of values) tr.appendChild(el("td", v));
  return tr;
}

/** The one row of a table body that lists nothing: a cell across every column that says why. */
export function emptyRow(tbody, text) {
  const td = el("td", text, "empty-row");
  td.colSpan = tbody.closest("table").querySelectorAll("thead th").length;
  const tr = el("tr"); tr.appendChild(td);
  tbody.appendChild(tr);
}

/** An <option> with this value and text (the value, when no text is given). */
export function option(value, text = value) {
  const o = el("option", text);
  o.value = value;
  return o;
}

/** Show a line in the page's status line (#message). */
export function say(text) { $("message").textContent = text; }

/** Whether a key event's target is a field the person is typing into. */
export function typing(target) {
  const tag = target && target.tagName;
  return tag === "INPUT" || tag === "TEXTAREA" || tag === "SELECT" || Boolean(target && target.isContentEditable);
}
