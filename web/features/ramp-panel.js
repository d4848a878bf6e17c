// The ramp panel: stops, picker, fields and undo/redo (buttons, keys), separate as the only code that edits the ramp.

import { clampPosition, fromDocument, insertStop, moveStop, parseWidth, recolorStop, removeStop,
  sortStops, stopBands } from "../ramp-math.js";
import { $ } from "./dom.js";
import { toast } from "./notify.js";

/** Replace the ramp under edit with a document (preset, import, library): one undo step
 * (none with ``record: false``, for the ramp a share link opens). */
export function applyDocument(store, doc, { libraryId = null, record = true } = {}) {
  const ramp = fromDocument(doc);
  store.set({ libraryId, savedKey: null, readOnly: false });
  store.setRamp(ramp, { record });
  store.select(ramp.stops[ramp.stops.length - 1].id);
}

function deepActive() {
  let a = document.activeElement;
  while (a?.shadowRoot?.activeElement) a = a.shadowRoot.activeElement;
  return a;
}

const isTextEntry = (node) =>
  node?.tagName === "TEXTAREA" ||
  (node?.tagName === "INPUT" && !["range", "checkbox", "color", "button", "file"].includes(node.type));

/** Which stops the table drops at this width, in words ("" when none). */
export function unreachedMessage(ramp) {
  const sorted = sortStops(ramp.stops);
  const lost = stopBands(ramp).map((b, i) => [b, i]).filter(([b]) => !b.shown);
  if (!lost.length) return "";
  const names = lost.map(([, i]) => `stop ${i + 1} (${sorted[i].color} at ${sorted[i].position.toFixed(3)})`);
  const what = names.length > 1 ? `${names.slice(0, -1).join(", ")} and ${names.at(-1)} fall` : `${names[0]} falls`;
  return `${what[0].toUpperCase()}${what.slice(1)} between two texel centres: no texel shows it ` +
    `at width ${ramp.width}. Move it or widen the table.`;
}

export function install(store) {
  const el = {
    name: $("#ramp-name"),
    undo: $("#undo"),
    redo: $("#redo"),
    editor: $("#editor"),
    interpolation: $("#interpolation"),
    colorSpace: $("#color-space"),
    width: $("#width"),
    widthError: $("#width-error"),
    stopPosition: $("#stop-position"),
    stopDelete: $("#stop-delete"),
    picker: $("#picker"),
    stopsWarning: $("#stops-warning"),
    snap: $("#snap-texels"),
  };

  function selectedStop(state = store.get()) {
    return state.ramp.stops.find((s) => s.id === state.selected) || null;
  }

  function render(state) {
    const { ramp } = state;
    if (!ramp.stops.some((s) => s.id === state.selected)) {
      store.select(ramp.stops[ramp.stops.length - 1].id);
      return; // select() re-enters with the fixed selection
    }
    el.editor.ramp = ramp;
    el.editor.selected = state.selected;
    el.editor.snap = state.prefs.snapTexels;
    el.snap.checked = state.prefs.snapTexels;
    if (document.activeElement !== el.name) el.name.value = ramp.name;
    el.interpolation.value = ramp.interpolation;
    el.colorSpace.value = ramp.color_space;
    el.colorSpace.disabled = ramp.interpolation === "constant";
    el.colorSpace.title = el.colorSpace.disabled ? "Only used between stops (not for constant)" : "";
    if (document.activeElement !== el.width) el.width.value = String(ramp.width);
    const stop = selectedStop(state);
    if (stop) {
      el.picker.value = stop.color;
      if (document.activeElement !== el.stopPosition) el.stopPosition.value = stop.position.toFixed(4).replace(/0+$/, "").replace(/\.$/, ".0");
    }
    el.stopDelete.disabled = ramp.stops.length <= 1;
    el.stopsWarning.textContent = unreachedMessage(ramp);
    el.undo.disabled = !store.canUndo();
    el.redo.disabled = !store.canRedo();
  }

  function setStops(stops, selected) {
    store.setRamp({ stops });
    if (selected) store.select(selected);
  }

  el.editor.addEventListener("stop-select", (e) => store.select(e.detail.id));
  el.editor.addEventListener("stop-add", (e) => {
    const { stops, id } = insertStop(store.get().ramp.stops, e.detail.position, e.detail.color);
    if (!id) return toast("A ramp holds at most 256 stops", { error: true });
    setStops(stops, id);
    requestAnimationFrame(() => el.editor.focusStop(id));
  });
  el.editor.addEventListener("stop-move", (e) => {
    const { id, position, phase } = e.detail;
    if (phase === "start") store.begin();
    if (phase === "move" || phase === "key") setStops(moveStop(store.get().ramp.stops, id, position));
    if (phase === "end") store.end();
  });
  el.editor.addEventListener("stop-remove", (e) => removeSelected(e.detail.id));
  el.editor.addEventListener("stop-fields", () => {
    el.picker.input.focus();
    el.picker.input.select(); // typing replaces the colour, as after Tab
  });

  function removeSelected(id = store.get().selected) {
    const { stops, id: next } = removeStop(store.get().ramp.stops, id);
    if (stops === store.get().ramp.stops) return;
    setStops(stops, next);
    requestAnimationFrame(() => el.editor.focusStop(next));
  }
  el.stopDelete.addEventListener("click", () => removeSelected());
  el.snap.addEventListener("change", () => store.set({ prefs: { ...store.get().prefs, snapTexels: el.snap.checked } }));

  el.picker.addEventListener("color-change", (e) => {
    const { hex, phase } = e.detail;
    const stop = selectedStop();
    if (!stop) return;
    if (phase === "start") store.begin();
    if (phase !== "start") store.setRamp({ stops: recolorStop(store.get().ramp.stops, stop.id, hex) });
    if (phase === "end") store.end();
  });

  el.stopPosition.addEventListener("change", () => {
    const stop = selectedStop();
    const p = Number(el.stopPosition.value);
    if (!stop || !Number.isFinite(p)) return render(store.get());
    setStops(moveStop(store.get().ramp.stops, stop.id, clampPosition(p)));
    el.stopPosition.value = String(clampPosition(p));
  });

  el.name.addEventListener("change", () => store.setRamp({ name: el.name.value.trim().slice(0, 200) }));
  el.name.addEventListener("keydown", (e) => e.key === "Enter" && el.name.blur());
  el.interpolation.addEventListener("change", () => store.setRamp({ interpolation: el.interpolation.value }));
  el.colorSpace.addEventListener("change", () => store.setRamp({ color_space: el.colorSpace.value }));

  function commitWidth() {
    const w = parseWidth(el.width.value);
    if (w === null) {
      el.widthError.textContent = "Width must be a whole number of texels from 2 to 4096";
      el.width.setAttribute("aria-invalid", "true");
      return;
    }
    el.widthError.textContent = "";
    el.width.setAttribute("aria-invalid", "false");
    store.setRamp({ width: w });
  }
  el.width.addEventListener("change", commitWidth);
  el.width.addEventListener("keydown", (e) => e.key === "Enter" && commitWidth());

  // Undo/redo keys (Ctrl+S is the library's): a text field keeps its own undo.
  document.addEventListener("keydown", (e) => {
    const mod = e.ctrlKey || e.metaKey;
    if (!mod) return;
    const key = e.key.toLowerCase();
    if (isTextEntry(deepActive())) return; // the field's own undo
    if (key === "z" && !e.shiftKey) {
      e.preventDefault();
      store.undo();
    } else if ((key === "z" && e.shiftKey) || key === "y") {
      e.preventDefault();
      store.redo();
    }
  });
  el.undo.addEventListener("click", () => store.undo());
  el.redo.addEventListener("click", () => store.redo());

  return { render };
}
