// The presets menu: the server's presets as swatches, opened one click each; separate as its
// own small menu. ``list()`` gives them to the compare view.

import { api, listOf } from "../api.js";
import { $ } from "./dom.js";
import { gradientCss } from "./library-row.js";
import { toast } from "./notify.js";
import { applyDocument } from "./ramp-panel.js";

function normalizePreset(p, i) {
  const doc = p.stops ? p : p.ramp || p.document || p;
  const name = p.name || doc.name || p.id || `Preset ${i + 1}`;
  return { id: String(p.id ?? p.key ?? name), name, doc: { ...doc, name: doc.name || name } };
}

/** A button showing a ramp as a gradient chip and its name. */
export function swatch(item, onPick) {
  const b = document.createElement("button");
  b.type = "button";
  b.className = "swatch-btn";
  b.dataset.id = item.id;
  b.innerHTML = `<span class="chip"></span><span class="title"></span>`;
  b.querySelector(".chip").style.background = gradientCss(item.doc);
  b.querySelector(".title").textContent = item.name;
  b.addEventListener("click", () => onPick(item));
  return b;
}

export function install(store) {
  const menu = $("#presets");
  const grid = menu.querySelector(".swatches");
  let presets = [];

  async function load() {
    try {
      presets = listOf(await api.presets(), "presets").map(normalizePreset).filter((p) => p.doc.stops);
      grid.replaceChildren(...presets.map((p) => swatch(p, pick)));
    } catch (err) {
      toast(`Presets: ${err.message}`, { error: true });
    }
  }

  function pick(p) {
    menu.open = false;
    applyDocument(store, p.doc);
  }
  menu.addEventListener("keydown", (e) => {
    if (e.key === "Escape" && menu.open) {
      menu.open = false;
      menu.querySelector("summary").focus();
    }
  });
  document.addEventListener("pointerdown", (e) => {
    if (menu.open && !menu.contains(e.target)) menu.open = false;
  });

  return { load, list: () => presets };
}
