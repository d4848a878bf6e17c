// The editor's wiring: one store, the components, and the API. The maths lives in
// color.js / ramp-math.js / render-request.js and the widgets in components/.

import { ApiError, api, listOf, textureUrl } from "./api.js";
import "./components/color-picker.js";
import "./components/mesh-picker.js";
import "./components/ramp-editor.js";
import "./components/render-view.js";
import "./components/texel-strip.js";
import { formatHex } from "./color.js";
import {
  clamp,
  clampPosition,
  evaluate,
  fromDocument,
  insertStop,
  moveStop,
  parseWidth,
  recolorStop,
  removeStop,
  toDocument,
} from "./ramp-math.js";
import { DEFAULT_VIEW, OUTLINE_KINDS, UP_AXES, previewSize, renderRequest, wrapDegrees } from "./render-request.js";
import { debounce, liveRequest } from "./schedule.js";
import { createStore } from "./store.js";

const $ = (sel) => document.querySelector(sel);
const SESSION_KEY = "shade-table.session";
const TOKENS_KEY = "shade-table.tokens";
const RENDER_INTERVAL_MS = 100;
const RAMP_EXTS = ["shd", "ggr", "tres", "png", "json"];
const MESH_EXTS = ["obj", "gltf", "glb", "stl", "ply", "off", "zip"];
const EXPORT_EXT = { png16: "png", three: "png" };
const CONFIRM_MS = 4000; // how long a "Delete?" waits for its second press

const DEFAULT_RAMP = {
  name: "Lander two-tone",
  stops: [{ position: 0, color: "#66667f" }, { position: 0.375, color: "#ffffff" }],
  interpolation: "constant",
  color_space: "srgb",
  width: 32,
};

const clone = (x) => JSON.parse(JSON.stringify(x));

// ---------------------------------------------------------------- state

function readJSON(key, fallback) {
  try {
    const v = JSON.parse(localStorage.getItem(key));
    return v ?? fallback;
  } catch {
    return fallback;
  }
}

function writeJSON(key, value) {
  try {
    localStorage.setItem(key, JSON.stringify(value));
  } catch {
    /* private mode or full: the session just isn't kept */
  }
}

function initialState() {
  const saved = readJSON(SESSION_KEY, null);
  let ramp;
  try {
    ramp = fromDocument(saved?.ramp?.stops?.length ? saved.ramp : DEFAULT_RAMP);
  } catch {
    ramp = fromDocument(DEFAULT_RAMP);
  }
  const view = clone(DEFAULT_VIEW);
  if (saved?.view) {
    for (const k of Object.keys(view)) {
      if (saved.view[k] === undefined) continue;
      view[k] = typeof view[k] === "object" && view[k] !== null
        ? { ...view[k], ...saved.view[k] } : saved.view[k];
    }
    for (const k of OUTLINE_KINDS) {
      view.outline[k] = { ...DEFAULT_VIEW.outline[k], ...(saved.view.outline?.[k] || {}) };
    }
    if (!UP_AXES.includes(view.camera.up)) view.camera.up = DEFAULT_VIEW.camera.up;
  }
  return { ramp, selected: ramp.stops[ramp.stops.length - 1].id, view,
           libraryId: saved?.libraryId ?? null };
}

const store = createStore(initialState());
const tokens = readJSON(TOKENS_KEY, {});

// ---------------------------------------------------------------- elements

const el = {
  name: $("#ramp-name"),
  preset: $("#preset"),
  undo: $("#undo"),
  redo: $("#redo"),
  importBtn: $("#import"),
  importFile: $("#import-file"),
  exportFormat: $("#export-format"),
  exportBtn: $("#export"),
  save: $("#save"),
  editor: $("#editor"),
  stopsError: $("#stops-error"),
  strip: $("#strip"),
  tableInfo: $("#table-info"),
  interpolation: $("#interpolation"),
  colorSpace: $("#color-space"),
  width: $("#width"),
  widthError: $("#width-error"),
  stopPosition: $("#stop-position"),
  stopDelete: $("#stop-delete"),
  picker: $("#picker"),
  library: $("#library"),
  saveStatus: $("#save-status"),
  libraryError: $("#library-error"),
  view: $("#view"),
  mesh: $("#mesh"),
  meshError: $("#mesh-error"),
  lightAz: $("#light-az"),
  lightEl: $("#light-el"),
  camYaw: $("#cam-yaw"),
  camPitch: $("#cam-pitch"),
  camZoom: $("#cam-zoom"),
  camUp: $("#cam-up"),
  olColor: $("#ol-color"),
  outlineError: $("#outline-error"),
  baseOn: $("#base-on"),
  baseColor: $("#base-color"),
  background: $("#background"),
  mapping: $("#mapping"),
  shading: $("#shading"),
  drop: $("#drop"),
  toast: $("#toast"),
};

let toastTimer = null;
function toast(message, { error = false, ms = 3200 } = {}) {
  el.toast.textContent = message;
  el.toast.classList.toggle("error", error);
  el.toast.classList.add("on");
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => el.toast.classList.remove("on"), ms);
}

/** Put an API error's message next to the field it names; returns whether it found one. */
function showFieldError(err) {
  const field = err?.field || "";
  const target =
    /^(stops|ramp\.stops)/.test(field) ? el.stopsError
    : /(^|\.)width$/.test(field) && !/outline/.test(field) ? el.widthError
    : /^mesh/.test(field) ? el.meshError
    : /^outline/.test(field) ? el.outlineError
    : null;
  if (!target) return false;
  target.textContent = err.message;
  return true;
}

function clearFieldErrors(...targets) {
  for (const t of targets) t.textContent = "";
}

// ---------------------------------------------------------------- ramp UI

function selectedStop(state = store.get()) {
  return state.ramp.stops.find((s) => s.id === state.selected) || null;
}

function renderRampUI(state) {
  const { ramp } = state;
  if (!ramp.stops.some((s) => s.id === state.selected)) {
    store.select(ramp.stops[ramp.stops.length - 1].id);
    return; // select() re-enters with the fixed selection
  }
  el.editor.ramp = ramp;
  el.editor.selected = state.selected;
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
  el.undo.disabled = !store.canUndo();
  el.redo.disabled = !store.canRedo();
  document.title = `${ramp.name || "Untitled ramp"} · shade-table`;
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

function removeSelected(id = store.get().selected) {
  const { stops, id: next } = removeStop(store.get().ramp.stops, id);
  if (stops === store.get().ramp.stops) return;
  setStops(stops, next);
  requestAnimationFrame(() => el.editor.focusStop(next));
}
el.stopDelete.addEventListener("click", () => removeSelected());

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
  if (!stop || !Number.isFinite(p)) return renderRampUI(store.get());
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

// ---------------------------------------------------------------- sampling (the strip)

function onSampled(r) {
  answeredSampleKey = sampledKey;
  if (!r.ok) {
    sampledKey = null;
    if (!showFieldError(r.error)) el.stopsError.textContent = r.error.message;
    return;
  }
  const { doc, body, ms } = r.value;
  clearFieldErrors(el.stopsError, el.widthError);
  el.strip.texels = body.texels;
  el.strip.dataset.seq = String(r.seq);
  el.strip.dataset.stops = JSON.stringify(doc.stops);
  const space = doc.interpolation === "constant" ? "" : ` · ${el.colorSpace.selectedOptions[0].textContent}`;
  el.tableInfo.textContent = `${body.width} texels · ${doc.interpolation}${space} · ${ms} ms`;
}
let sampledKey = null; // the document last asked for: the same one is not asked for twice
let answeredSampleKey = null; // the document the strip (or its error) last answered for
const sampler = liveRequest(async (signal) => {
  const doc = toDocument(store.get().ramp);
  sampledKey = JSON.stringify(doc);
  const t0 = performance.now();
  const body = await api.sample(doc, { signal });
  return { doc, body, ms: Math.round(performance.now() - t0) };
}, onSampled, { interval: 50, maxWait: 300 });
function scheduleSample() {
  if (JSON.stringify(toDocument(store.get().ramp)) !== sampledKey) sampler.schedule();
}

// ---------------------------------------------------------------- rendering (the preview)

let renderSize = [512, 512];
let renderedKey = null;
let answeredRenderKey = null; // the request the preview (or its error) last answered for
const renderKey = (body) => JSON.stringify(body);
function onRendered(r) {
  answeredRenderKey = renderedKey;
  el.view.busy = false;
  if (!r.ok) {
    renderedKey = null;
    if (!showFieldError(r.error)) el.view.error = r.error.message;
    return;
  }
  clearFieldErrors(el.meshError, el.outlineError);
  const { body, response } = r.value;
  const { image, timings } = response;
  el.view.show(image.startsWith("data:") ? image : `data:image/png;base64,${image}`, { seq: r.seq, timings });
  // What the image shows, for anyone checking that the newest edit won.
  el.view.dataset.stops = JSON.stringify(body.ramp.stops);
  el.view.dataset.mesh = body.mesh;
}
const renderer = liveRequest(async (signal) => {
  const state = store.get();
  const body = renderRequest(state.ramp, state.view, renderSize);
  renderedKey = renderKey(body);
  el.view.busy = true;
  return { body, response: await api.render(body, { signal }) };
}, onRendered, { interval: RENDER_INTERVAL_MS, maxWait: 400 });
function scheduleRender() {
  const { ramp, view } = store.get();
  if (view.mesh && renderKey(renderRequest(ramp, view, renderSize)) !== renderedKey) renderer.schedule();
}

new ResizeObserver(([entry]) => {
  const { width, height } = entry.contentRect;
  const next = previewSize(width, height, devicePixelRatio);
  if (next[0] !== renderSize[0] || next[1] !== renderSize[1]) {
    renderSize = next;
    scheduleRender();
  }
}).observe(el.view);

// ---------------------------------------------------------------- view controls

function renderViewUI({ view }) {
  const setRange = (input, value, fmt = (v) => `${Math.round(v)}°`) => {
    if (document.activeElement !== input) input.value = String(value);
    input.nextElementSibling.textContent = fmt(value);
  };
  setRange(el.lightAz, view.light.azimuth);
  setRange(el.lightEl, view.light.elevation);
  setRange(el.camYaw, view.camera.yaw);
  setRange(el.camPitch, view.camera.pitch);
  setRange(el.camZoom, view.camera.zoom, (v) => `${Number(v).toFixed(2)}×`);
  el.camUp.value = view.camera.up || "auto";
  for (const k of OUTLINE_KINDS) {
    $(`#ol-${k}`).checked = view.outline[k].on;
    const w = $(`#ol-${k}-w`);
    if (document.activeElement !== w) w.value = String(view.outline[k].width);
    w.disabled = !view.outline[k].on;
  }
  $("#ol-crease-a").value = String(view.outline.crease.angle);
  $("#ol-crease-a").disabled = !view.outline.crease.on;
  el.olColor.value = view.outline.color;
  el.baseOn.checked = !!view.baseColor;
  el.baseColor.value = view.baseColor || "#ffffff";
  el.baseColor.disabled = !view.baseColor;
  el.background.value = view.background;
  el.mapping.value = view.mapping;
  el.shading.value = view.shading;
  if (el.mesh.value !== view.mesh && el.mesh.meshes.some((m) => m.id === view.mesh)) el.mesh.value = view.mesh;
}

const patchView = (fn) => {
  const view = clone(store.get().view);
  fn(view);
  store.setView(view);
};

el.lightAz.addEventListener("input", () => patchView((v) => (v.light.azimuth = Number(el.lightAz.value))));
el.lightEl.addEventListener("input", () => patchView((v) => (v.light.elevation = Number(el.lightEl.value))));
el.camYaw.addEventListener("input", () => patchView((v) => (v.camera.yaw = Number(el.camYaw.value))));
el.camPitch.addEventListener("input", () => patchView((v) => (v.camera.pitch = Number(el.camPitch.value))));
el.camZoom.addEventListener("input", () => patchView((v) => (v.camera.zoom = Number(el.camZoom.value))));
el.camUp.addEventListener("change", () => patchView((v) => (v.camera.up = el.camUp.value)));
for (const k of OUTLINE_KINDS) {
  $(`#ol-${k}`).addEventListener("change", (e) => patchView((v) => (v.outline[k].on = e.target.checked)));
  $(`#ol-${k}-w`).addEventListener("change", (e) => {
    const w = Number(e.target.value);
    if (!(w > 0 && w <= 64)) {
      el.outlineError.textContent = "Line widths are pixels, above 0 and at most 64";
      return;
    }
    el.outlineError.textContent = "";
    patchView((v) => (v.outline[k].width = w));
  });
}
$("#ol-crease-a").addEventListener("change", (e) => {
  const a = clamp(Number(e.target.value) || 40, 1, 179);
  patchView((v) => (v.outline.crease.angle = a));
});
el.olColor.addEventListener("input", () => patchView((v) => (v.outline.color = el.olColor.value)));
el.baseOn.addEventListener("change", () => patchView((v) => (v.baseColor = el.baseOn.checked ? el.baseColor.value : null)));
el.baseColor.addEventListener("input", () => patchView((v) => (v.baseColor = el.baseColor.value)));
el.background.addEventListener("input", () => patchView((v) => (v.background = el.background.value)));
el.mapping.addEventListener("change", () => patchView((v) => (v.mapping = el.mapping.value)));
el.shading.addEventListener("change", () => patchView((v) => (v.shading = el.shading.value)));

el.view.addEventListener("orbit", (e) => {
  const { dyaw, dpitch } = e.detail;
  if (!dyaw && !dpitch) return;
  patchView((v) => {
    v.camera.yaw = Math.round(wrapDegrees(v.camera.yaw + dyaw) * 10) / 10;
    v.camera.pitch = Math.round(clamp(v.camera.pitch + dpitch, -89, 89) * 10) / 10;
  });
});
el.view.addEventListener("light-drag", (e) => {
  const { dazimuth, delevation } = e.detail;
  if (!dazimuth && !delevation) return;
  patchView((v) => {
    v.light.azimuth = Math.round(wrapDegrees(v.light.azimuth + dazimuth));
    v.light.elevation = Math.round(clamp(v.light.elevation + delevation, -90, 90));
  });
});
el.view.addEventListener("zoom", (e) => {
  patchView((v) => (v.camera.zoom = Math.round(clamp(v.camera.zoom * e.detail.factor, 0.25, 4) * 100) / 100));
});

// ---------------------------------------------------------------- meshes

function normalizeMesh(m) {
  if (typeof m === "string") return { id: m, name: m };
  return { ...m, id: m.id ?? m.name, name: m.name ?? m.id };
}

async function loadMeshes(select) {
  try {
    const list = listOf(await api.meshes(), "meshes").map(normalizeMesh);
    el.mesh.meshes = list;
    const { view } = store.get();
    const want = select ?? view.mesh;
    const id = list.some((m) => m.id === want) ? want
      : list.some((m) => m.id === DEFAULT_VIEW.mesh) ? DEFAULT_VIEW.mesh : list[0]?.id;
    if (id) {
      el.mesh.value = id;
      if (id !== view.mesh) patchView((v) => (v.mesh = id));
    }
  } catch (err) {
    el.meshError.textContent = `Meshes: ${err.message}`;
  }
}

el.mesh.addEventListener("change", (e) => {
  el.meshError.textContent = "";
  patchView((v) => (v.mesh = e.detail.id));
});
el.mesh.addEventListener("mesh-file", (e) => uploadMesh(e.detail.file));

async function uploadMesh(file) {
  el.meshError.textContent = "";
  el.mesh.progress = 0;
  try {
    const rec = normalizeMesh(await api.uploadMesh(file, (p) => (el.mesh.progress = p)));
    el.mesh.progress = null;
    await loadMeshes(rec.id);
    if (!el.mesh.meshes.some((m) => m.id === rec.id)) {
      el.mesh.meshes = [...el.mesh.meshes, { ...rec, uploaded: true }];
      el.mesh.value = rec.id;
      patchView((v) => (v.mesh = rec.id));
    }
    const warn = rec.warnings?.length ? ` (${rec.warnings.length} warning${rec.warnings.length > 1 ? "s" : ""})` : "";
    toast(`Uploaded ${rec.name}${warn}`);
  } catch (err) {
    el.mesh.progress = null;
    el.mesh.error = err.message;
    el.meshError.textContent = err instanceof ApiError ? err.message : String(err);
  }
}

// ---------------------------------------------------------------- presets

let presets = [];
function normalizePreset(p, i) {
  const doc = p.stops ? p : p.ramp || p.document || p;
  const name = p.name || doc.name || p.id || `Preset ${i + 1}`;
  return { id: String(p.id ?? p.key ?? name), name, doc: { ...doc, name: doc.name || name } };
}

async function loadPresets() {
  try {
    presets = listOf(await api.presets(), "presets").map(normalizePreset).filter((p) => p.doc.stops);
    for (const p of presets) {
      const o = document.createElement("option");
      o.value = p.id;
      o.textContent = p.name;
      el.preset.append(o);
    }
  } catch (err) {
    toast(`Presets: ${err.message}`, { error: true });
  }
}

el.preset.addEventListener("change", () => {
  const p = presets.find((x) => x.id === el.preset.value);
  el.preset.value = "";
  if (p) applyDocument(p.doc);
});

/** Replace the ramp under edit with a document (preset, import, library): one undo step. */
function applyDocument(doc, { libraryId = null } = {}) {
  const ramp = fromDocument(doc);
  store.set({ libraryId });
  store.setRamp(ramp);
  store.select(ramp.stops[ramp.stops.length - 1].id);
}

// ---------------------------------------------------------------- import / export

async function importFile(file) {
  try {
    const body = await api.importRamp(file);
    const doc = body.stops ? body : body.ramp || body;
    if (!doc.name) doc.name = file.name.replace(/\.[^.]+$/, "");
    applyDocument(doc);
    toast(`Imported ${file.name}: ${doc.stops.length} stops, ${doc.width ?? "?"} texels`);
  } catch (err) {
    toast(`Import failed: ${err.message}`, { error: true, ms: 6000 });
  }
}

el.importBtn.addEventListener("click", () => el.importFile.click());
el.importFile.addEventListener("change", () => {
  const file = el.importFile.files[0];
  el.importFile.value = "";
  if (file) importFile(file);
});

function slug(name) {
  return (name || "ramp").toLowerCase().replace(/[^a-z0-9]+/g, "-").replace(/^-|-$/g, "") || "ramp";
}

el.exportBtn.addEventListener("click", async () => {
  const format = el.exportFormat.value;
  const doc = toDocument(store.get().ramp);
  el.exportBtn.disabled = true;
  try {
    const { blob, filename } = await api.exportRamp(doc, format);
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = filename || `${slug(doc.name)}.${EXPORT_EXT[format] || format}`;
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  } catch (err) {
    if (!showFieldError(err)) toast(`Export failed: ${err.message}`, { error: true, ms: 6000 });
  } finally {
    el.exportBtn.disabled = false;
  }
});

// Drop a file anywhere: ramps import, meshes upload.
let dragDepth = 0;
const hasFiles = (e) => [...(e.dataTransfer?.types || [])].includes("Files");
window.addEventListener("dragenter", (e) => {
  if (!hasFiles(e)) return;
  e.preventDefault();
  dragDepth++;
  el.drop.hidden = false;
});
window.addEventListener("dragover", (e) => hasFiles(e) && e.preventDefault());
window.addEventListener("dragleave", () => {
  dragDepth = Math.max(0, dragDepth - 1);
  if (!dragDepth) el.drop.hidden = true;
});
window.addEventListener("drop", (e) => {
  if (!hasFiles(e)) return;
  e.preventDefault();
  dragDepth = 0;
  el.drop.hidden = true;
  handleDroppedFile(e.dataTransfer.files[0]);
});

function handleDroppedFile(file) {
  if (!file) return;
  const ext = file.name.split(".").pop().toLowerCase();
  if (RAMP_EXTS.includes(ext)) importFile(file);
  else if (MESH_EXTS.includes(ext)) uploadMesh(file);
  else toast(`Don't know what to do with .${ext} files`, { error: true });
}

// ---------------------------------------------------------------- library

function gradientCss(doc) {
  try {
    const ramp = fromDocument(doc);
    const n = 24;
    const cols = [];
    for (let i = 0; i < n; i++) {
      const [r, g, b] = evaluate(ramp, (i + 0.5) / n);
      const hex = formatHex({ r, g, b });
      cols.push(`${hex} ${(i / n) * 100}% ${((i + 1) / n) * 100}%`);
    }
    return `linear-gradient(90deg, ${cols.join(", ")})`;
  } catch {
    return "none";
  }
}

function normalizeSaved(item) {
  const doc = item.stops ? item : item.ramp || item.document || null;
  return { id: item.id, name: item.name || doc?.name || item.id, doc, updated: item.updated_at || item.created_at };
}

async function loadLibrary() {
  let items = [];
  try {
    items = listOf(await api.library(), "ramps").map(normalizeSaved).filter((x) => x.id);
  } catch (err) {
    el.library.innerHTML = `<li class="empty">Library unavailable: ${escapeHtml(err.message)}</li>`;
    return;
  }
  el.library.replaceChildren();
  if (!items.length) {
    el.library.innerHTML = `<li class="empty">Nothing saved yet. Save keeps the ramp here and gives it a texture URL.</li>`;
    return;
  }
  const current = store.get().libraryId;
  for (const item of items) el.library.append(libraryRow(item, item.id === current));
}

const ICON_LINK = `<svg viewBox="0 0 16 16" aria-hidden="true"><path d="M6.5 9.5l3-3"/>
  <path d="M7.5 4.5l1-1a2.8 2.8 0 0 1 4 4l-1 1"/><path d="M8.5 11.5l-1 1a2.8 2.8 0 0 1-4-4l1-1"/></svg>`;
const ICON_TRASH = `<svg viewBox="0 0 16 16" aria-hidden="true"><path d="M3 4.5h10"/>
  <path d="M6.5 4.5V3h3v1.5"/><path d="M4.5 4.5l.6 8.5h5.8l.6-8.5"/></svg>`;

/** One saved ramp: open it, copy its texture URL, and (with this browser's token) delete it. */
function libraryRow(item, current) {
  const li = document.createElement("li");
  li.dataset.id = item.id;
  if (current) li.setAttribute("aria-current", "true");
  const mine = tokens[item.id] ? "editable" : "read-only";
  const name = escapeHtml(item.name);
  const shareId = `share-${item.id}`;
  li.innerHTML = `<div class="row">
      <button type="button" class="open" title="Open ${name} (${mine})">
        <span class="chip"></span><span class="title"></span><span class="meta"></span></button>
      <button type="button" class="act link" title="Copy texture URL" aria-label="Copy texture URL of ${name}"
        aria-expanded="false" aria-controls="${escapeHtml(shareId)}">${ICON_LINK}</button>
    </div>
    <div class="share" id="${escapeHtml(shareId)}" role="group" aria-label="Texture URL of ${name}" hidden>
      <select class="fmt" aria-label="Texture format"></select>
      <input class="url" readonly aria-label="Texture URL" spellcheck="false">
      <button type="button" class="copy">Copy</button>
      <button type="button" class="close" aria-label="Close" title="Close (Esc)">✕</button>
    </div>`;
  li.querySelector(".chip").style.background = item.doc ? gradientCss(item.doc) : "#333";
  li.querySelector(".title").textContent = item.name;
  li.querySelector(".meta").textContent = tokens[item.id] ? "✎" : "";
  li.querySelector(".open").addEventListener("click", () => openSaved(item));

  // Copy texture URL: the row button copies the .png URL and shows the field, where any of
  // the export menu's formats can be picked (e.g. .tres for Godot) and copied.
  const link = li.querySelector(".link");
  const share = li.querySelector(".share");
  const fmt = share.querySelector(".fmt");
  const url = share.querySelector(".url");
  for (const o of el.exportFormat.options) {
    const opt = new Option(`.${o.value}`, o.value);
    opt.title = o.textContent;
    fmt.append(opt);
  }
  fmt.value = "png";
  const sync = () => (url.value = textureUrl(item.id, fmt.value));
  sync();
  const closeShare = () => {
    share.hidden = true;
    link.setAttribute("aria-expanded", "false");
    link.focus();
  };
  link.addEventListener("click", () => {
    share.hidden = false;
    link.setAttribute("aria-expanded", "true");
    copyUrl(url);
  });
  fmt.addEventListener("change", sync);
  share.querySelector(".copy").addEventListener("click", () => copyUrl(url));
  share.querySelector(".close").addEventListener("click", closeShare);
  share.addEventListener("keydown", (e) => e.key === "Escape" && (e.preventDefault(), closeShare()));

  if (tokens[item.id]) li.querySelector(".row").append(deleteButton(item));
  return li;
}

/** Copy a texture URL field's value; without a clipboard, select the field for Ctrl+C. */
async function copyUrl(field) {
  const ext = field.value.slice(field.value.lastIndexOf(".") + 1);
  try {
    if (!navigator.clipboard?.writeText) throw new Error("no clipboard");
    await navigator.clipboard.writeText(field.value);
    toast(`Copied the texture URL (.${ext})`);
  } catch {
    field.focus();
    field.select();
    toast("Clipboard unavailable: the URL is selected, press Ctrl+C to copy it");
  }
}

/** Delete in two presses: the first turns the button into "Delete?" for a few seconds (Esc,
 * leaving it or waiting puts it back), the second deletes. */
function deleteButton(item) {
  const btn = document.createElement("button");
  btn.type = "button";
  btn.className = "act del";
  const idle = () => {
    clearTimeout(timer);
    timer = null;
    btn.classList.remove("confirm");
    btn.innerHTML = ICON_TRASH;
    btn.title = "Delete from the library";
    btn.setAttribute("aria-label", `Delete ${item.name}`);
  };
  let timer = null;
  idle();
  btn.addEventListener("click", () => {
    if (!timer) {
      btn.classList.add("confirm");
      btn.textContent = "Delete?";
      btn.title = "Press again to delete";
      btn.setAttribute("aria-label", `Confirm: delete ${item.name}`);
      el.libraryError.textContent = "";
      timer = setTimeout(idle, CONFIRM_MS);
      return;
    }
    idle();
    deleteSaved(item, btn);
  });
  btn.addEventListener("blur", () => timer && idle());
  btn.addEventListener("keydown", (e) => e.key === "Escape" && timer && (e.preventDefault(), idle()));
  return btn;
}

function forgetToken(id) {
  delete tokens[id];
  writeJSON(TOKENS_KEY, tokens);
  if (store.get().libraryId === id) {
    store.set({ libraryId: null });
    el.saveStatus.textContent = "";
    persist();
  }
}

async function deleteSaved(item, btn) {
  const rows = [...el.library.children];
  const index = rows.findIndex((li) => li.dataset.id === item.id);
  btn.disabled = true;
  el.libraryError.textContent = "";
  try {
    await api.deleteRamp(item.id, tokens[item.id]);
    forgetToken(item.id);
    toast(`Deleted ${item.name}`);
  } catch (err) {
    btn.disabled = false;
    if (err instanceof ApiError && err.status === 404) {
      forgetToken(item.id);
      el.libraryError.textContent = `${item.name} was already gone from the library`;
    } else if (err instanceof ApiError && err.status === 403) {
      el.libraryError.textContent = `Can't delete ${item.name}: the server refused this browser's edit token`;
      return;
    } else {
      el.libraryError.textContent = `Delete failed: ${err.message}`;
      return;
    }
  }
  await loadLibrary();
  // Keep the keyboard where it was: on the entry that took the deleted one's place.
  const next = el.library.children[Math.min(index, el.library.children.length - 1)];
  (next?.querySelector(".open") || el.save).focus();
}

function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}

async function openSaved(item) {
  try {
    const body = item.doc?.stops ? item : await api.getRamp(item.id);
    const doc = body.stops ? body : body.ramp || body.document || item.doc;
    applyDocument(doc, { libraryId: item.id });
    loadLibrary();
  } catch (err) {
    toast(`Can't open: ${err.message}`, { error: true });
  }
}

async function save() {
  const state = store.get();
  const doc = toDocument(state.ramp);
  const id = state.libraryId;
  el.save.disabled = true;
  try {
    if (id && tokens[id]) {
      try {
        await api.updateRamp(id, tokens[id], doc);
        el.saveStatus.textContent = `updated · ${id.slice(0, 8)}`;
        return;
      } catch (err) {
        if (!(err instanceof ApiError) || ![403, 404].includes(err.status)) throw err;
        // Gone or no longer ours: keep the work as a new entry rather than lose it.
      }
    }
    const rec = await api.createRamp(doc);
    tokens[rec.id] = rec.edit_token;
    writeJSON(TOKENS_KEY, tokens);
    store.set({ libraryId: rec.id });
    el.saveStatus.textContent = `saved · ${String(rec.id).slice(0, 8)}`;
    persist();
  } catch (err) {
    if (!showFieldError(err)) toast(`Save failed: ${err.message}`, { error: true, ms: 6000 });
  } finally {
    el.save.disabled = false;
    loadLibrary();
  }
}
el.save.addEventListener("click", save);

// ---------------------------------------------------------------- keyboard, persistence

function deepActive() {
  let a = document.activeElement;
  while (a?.shadowRoot?.activeElement) a = a.shadowRoot.activeElement;
  return a;
}

const isTextEntry = (node) =>
  node?.tagName === "TEXTAREA" ||
  (node?.tagName === "INPUT" && !["range", "checkbox", "color", "button", "file"].includes(node.type));

document.addEventListener("keydown", (e) => {
  const mod = e.ctrlKey || e.metaKey;
  if (!mod) return;
  const key = e.key.toLowerCase();
  if (key === "s") {
    e.preventDefault();
    save();
    return;
  }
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

function persist() {
  const s = store.get();
  writeJSON(SESSION_KEY, { ramp: toDocument(s.ramp), view: s.view, libraryId: s.libraryId });
}
const persistSoon = debounce(persist, 300);

store.subscribe((state, change) => {
  if (change.ramp || change.selection || change.other) renderRampUI(state);
  if (change.view) renderViewUI(state);
  if (change.ramp) {
    scheduleSample();
    scheduleRender();
  } else if (change.view) {
    scheduleRender();
  }
  if (change.ramp || change.view || change.other) persistSoon();
});

// ---------------------------------------------------------------- start

renderRampUI(store.get());
renderViewUI(store.get());
scheduleSample();
Promise.all([loadMeshes(), loadPresets(), loadLibrary()]).then(() => {
  scheduleRender();
  document.documentElement.dataset.ready = "true";
});

/** Nothing left to do: no sample or render in flight or waiting, and the strip and the preview
 * have answered for the current ramp and view at the preview's current size (measured here,
 * so a resize the ResizeObserver hasn't reported yet counts as unfinished). */
function settled() {
  if (!sampler.idle || !renderer.idle) return false;
  const { ramp, view } = store.get();
  if (answeredSampleKey !== JSON.stringify(toDocument(ramp))) return false;
  if (!view.mesh) return true;
  const box = el.view.getBoundingClientRect();
  const size = previewSize(box.width, box.height, devicePixelRatio);
  return answeredRenderKey === renderKey(renderRequest(ramp, view, size));
}

// For tests and the console: the store and whether the editor has settled, nothing else.
window.shadeTable = { store, settled };
