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
  el.mesh.addEventListener("mesh-remove", (e) => remove(e.detail.id));

  async function remove(id) {
    const m = el.mesh.meshes.find((x) => x.id === id);
    el.meshError.textContent = "";
    try {
      await api.deleteMesh(id);
      if (store.get().view.mesh === id) patch((v) => (v.mesh = DEFAULT_VIEW.mesh));
      await load(store.get().view.mesh);
      toast(`Removed ${m?.name ?? id}`);
    } catch (err) {
      el.meshError.textContent = `Can't remove ${m?.name ?? id}: ${err.message}`;
    }
  }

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
      // Name the file (the server's message may not), and say what the preview still shows.
      const message = err instanceof ApiError ? err.message : String(err);
      const named = message.includes(file.name) ? message : `${file.name}: ${message}`;
      const current = el.mesh.meshes.find((m) => m.id === store.get().view.mesh);
      el.mesh.error = `${file.name} was not added`;
      el.meshError.textContent = `${named}${current ? ` (the preview still shows ${current.name})` : ""}`;
    }
  }

  return { render, load, upload };
}
