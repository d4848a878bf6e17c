// The presets menu: lists the server's presets and opens one, separate as its own small menu.

import { api, listOf } from "../api.js";
import { $ } from "./dom.js";
import { toast } from "./notify.js";
import { applyDocument } from "./ramp-panel.js";

function normalizePreset(p, i) {
  const doc = p.stops ? p : p.ramp || p.document || p;
  const name = p.name || doc.name || p.id || `Preset ${i + 1}`;
  return { id: String(p.id ?? p.key ?? name), name, doc: { ...doc, name: doc.name || name } };
}

export function install(store) {
  const select = $("#preset");
  let presets = [];

  async function load() {
    try {
      presets = listOf(await api.presets(), "presets").map(normalizePreset).filter((p) => p.doc.stops);
      for (const p of presets) {
        const o = document.createElement("option");
        o.value = p.id;
        o.textContent = p.name;
        select.append(o);
      }
    } catch (err) {
      toast(`Presets: ${err.message}`, { error: true });
    }
  }

  select.addEventListener("change", () => {
    const p = presets.find((x) => x.id === select.value);
    select.value = "";
    if (p) applyDocument(store, p.doc);
  });

  return { load };
}
