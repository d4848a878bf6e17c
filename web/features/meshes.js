// The mesh list: load, pick and upload meshes, separate because meshes are their own server resource.

import { ApiError, api, listOf } from "../api.js";
import { DEFAULT_VIEW } from "../render-request.js";
import { $ } from "./dom.js";
import { toast } from "./notify.js";
import { patchView } from "./view-state.js";

function normalizeMesh(m) {
  if (typeof m === "string") return { id: m, name: m };
  return { ...m, id: m.id ?? m.name, name: m.name ?? m.id };
}

export function install(store) {
  const el = { mesh: $("#mesh"), meshError: $("#mesh-error") };
  const patch = (fn) => patchView(store, fn);

  /** Show the view's mesh once the list knows it. */
  function render({ view }) {
    if (el.mesh.value !== view.mesh && el.mesh.meshes.some((m) => m.id === view.mesh)) el.mesh.value = view.mesh;
  }

  async function load(select) {
    try {
      const list = listOf(await api.meshes(), "meshes").map(normalizeMesh);
      el.mesh.meshes = list;
      const { view } = store.get();
      const want = select ?? view.mesh;
      const id = list.some((m) => m.id === want) ? want
        : list.some((m) => m.id === DEFAULT_VIEW.mesh) ? DEFAULT_VIEW.mesh : list[0]?.id;
      if (id) {
        el.mesh.value = id;
        if (id !== view.mesh) patch((v) => (v.mesh = id));
      }
    } catch (err) {
      el.meshError.textContent = `Meshes: ${err.message}`;
    }
  }

  el.mesh.addEventListener("change", (e) => {
    el.meshError.textContent = "";
    patch((v) => (v.mesh = e.detail.id));
  });
  el.mesh.addEventListener("mesh-file", (e) => upload(e.detail.file));

  async function upload(file) {
    el.meshError.textContent = "";
    el.mesh.progress = 0;
    try {
      const rec = normalizeMesh(await api.uploadMesh(file, (p) => (el.mesh.progress = p)));
      el.mesh.progress = null;
      await load(rec.id);
      if (!el.mesh.meshes.some((m) => m.id === rec.id)) {
        el.mesh.meshes = [...el.mesh.meshes, { ...rec, uploaded: true }];
        el.mesh.value = rec.id;
        patch((v) => (v.mesh = rec.id));
      }
      const warn = rec.warnings?.length ? ` (${rec.warnings.length} warning${rec.warnings.length > 1 ? "s" : ""})` : "";
      toast(`Uploaded ${rec.name}${warn}`);
    } catch (err) {
      el.mesh.progress = null;
      el.mesh.error = err.message;
      el.meshError.textContent = err instanceof ApiError ? err.message : String(err);
    }
  }

  return { render, load, upload };
}
