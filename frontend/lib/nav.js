// The one header every page opens with: the app's name and the links between the pages.

import { el } from "/static/lib/dom.js";

const PAGES = [
  ["/", "Drive & record"],
  ["/label", "Label"],
  ["/train", "Train & models"],
  ["/eval", "Evaluate"],
];

function link(path, label) {
  if (path === location.pathname) return el("b", label);  // the page we are on
  const a = el("a", label);
  a.href = path;
  return a;
}

/** Put the app's name and the page links at the start of the page's <header>. */
export function mountNav() {
  const nav = el("nav");
  PAGES.forEach(([path, label], i) => {
    if (i) nav.append(" · ");
    nav.appendChild(link(path, label));
  });
  document.querySelector("header").prepend(el("h1", "rdlnav"), nav);
}
