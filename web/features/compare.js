// The compare view (the current ramp beside chosen presets or saved ramps, one
// /api/render/sheet request on the current mesh and view) and the turntable download; separate
// because they are the editor's only multi-image renders.

import { api, listOf } from "../api.js";
import { renderRequest } from "../render-request.js";
import { toDocument } from "../ramp-math.js";
import { $ } from "./dom.js";
import { downloadBlob, slug } from "./download.js";
import { gradientCss } from "./library-row.js";
import { toast } from "./notify.js";

const CELL = [256, 256];
const TURNTABLE_SIZE = [320, 320];

/** The preview's request for other purposes: its render fields, without what only /api/render takes. */
function baseBody(state, size) {
  const body = renderRequest(state.ramp, state.view, size);
  delete body.format;
  return body;
}

export function sheetBody(state, others) {
  const body = baseBody(state, CELL);
  delete body.ramp;
  const current = { ...toDocument(state.ramp), name: state.ramp.name || "current" };
  return { ...body, ramps: [current, ...others], labels: true, format: "png" };
}

export function turntableBody(state, format) {
  return { ...baseBody(state, TURNTABLE_SIZE), frames: 24, fps: 12, format };
}

export function install(store, { presets }) {
  const el = {
    open: $("#compare"),
    dialog: $("#compare-dialog"),
    pick: $("#compare-dialog .compare-pick"),
    image: $("#compare-image"),
    error: $("#compare-error"),
    close: $("#compare-close"),
    render: $("#compare-render"),
    turntable: $("#turntable"),
    turntableFormat: $("#turntable-format"),
  };
  const chosen = new Set();

  function option(id, name, doc) {
    const label = document.createElement("label");
    label.innerHTML = `<input type="checkbox"><span class="chip"></span><span class="title"></span>`;
    const box = label.querySelector("input");
    box.value = id;
    box.checked = chosen.has(id);
    box.addEventListener("change", () => (box.checked ? chosen.add(id) : chosen.delete(id)));
    label.querySelector(".chip").style.background = doc ? gradientCss(doc) : "#333";
    label.querySelector(".title").textContent = name;
    return label;
  }

  async function openDialog() {
    const rows = presets.list().map((p) => option(p.id, p.name, p.doc));
    try {
      const saved = listOf(await api.library(), "ramps");
      for (const s of saved) rows.push(option(s.id, `${s.name || s.id} (saved)`, s.ramp));
    } catch {
      /* presets alone still compare */
    }
    el.pick.replaceChildren(...rows);
    el.error.textContent = "";
    el.dialog.showModal();
  }

  async function renderSheet() {
    el.error.textContent = "";
    el.render.disabled = true;
    try {
      const blob = await api.sheet(sheetBody(store.get(), [...chosen]));
      if (el.image.src) URL.revokeObjectURL(el.image.src);
      el.image.src = URL.createObjectURL(blob);
      el.image.hidden = false;
    } catch (err) {
      el.error.textContent = `Compare failed: ${err.message}`;
    } finally {
      el.render.disabled = false;
    }
  }

  async function downloadTurntable() {
    const format = el.turntableFormat.value;
    el.turntable.disabled = true;
    toast("Rendering the turntable…");
    try {
      const state = store.get();
      downloadBlob(await api.turntable(turntableBody(state, format)),
        `${slug(state.ramp.name)}.turntable.${format}`);
    } catch (err) {
      toast(`Turntable failed: ${err.message}`, { error: true, ms: 6000 });
    } finally {
      el.turntable.disabled = false;
    }
  }

  el.open.addEventListener("click", openDialog);
  el.dialog.querySelector("form").addEventListener("submit", (e) => {
    e.preventDefault();
    renderSheet();
  });
  el.close.addEventListener("click", () => el.dialog.close());
  el.turntable.addEventListener("click", downloadTurntable);
}
