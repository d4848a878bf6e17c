// Ramp files in (import, drop anywhere), separate because it is the only code that reads user files.

import { api } from "../api.js";
import { $ } from "./dom.js";
import { toast } from "./notify.js";
import { applyDocument } from "./ramp-panel.js";

const RAMP_EXTS = ["shd", "ggr", "tres", "png", "json"];
const MESH_EXTS = ["obj", "gltf", "glb", "stl", "ply", "off", "zip"];

const hasFiles = (e) => [...(e.dataTransfer?.types || [])].includes("Files");

export function install(store, { uploadMesh }) {
  const el = {
    importBtn: $("#import"),
    importFile: $("#import-file"),
    drop: $("#drop"),
  };

  async function importFile(file) {
    try {
      const body = await api.importRamp(file);
      const doc = body.stops ? body : body.ramp || body;
      if (!doc.name) doc.name = file.name.replace(/\.[^.]+$/, "");
      applyDocument(store, doc);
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

  // Drop a file anywhere: ramps import, meshes upload.
  let dragDepth = 0;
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
}
