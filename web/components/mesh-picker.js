// <mesh-picker>: built-in and uploaded meshes, plus an upload button with a progress bar.
//
// Set ``meshes`` ([{id, name, triangles, ...}]) and ``value`` (an id). Dispatches ``change``
// {id} when the artist picks one, ``mesh-file`` {file} when one is chosen for upload and
// ``mesh-remove`` {id} to remove the selected upload; the app reports back with ``progress``
// (0..1, or null when done) and ``error``. Uploads are labelled with their triangle count and
// a short id, so two of the same name can be told apart; warnings fold to one line.

import { Component, html } from "./base.js";

const template = html(`
<style>
  :host { display: block; }
  .row { display: flex; gap: 6px; align-items: center; }
  select { flex: 1; min-width: 0; }
  select, button { font: inherit; color: var(--fg, #e6e7e9); background: var(--field, #17191c);
                   border: 1px solid var(--line, #3a3e44); border-radius: 4px; padding: 5px 6px;
                   height: 30px; }
  button { cursor: pointer; padding: 0 10px; white-space: nowrap; }
  button:hover { border-color: #5a5f66; }
  select:focus-visible, button:focus-visible { outline: none; border-color: var(--accent, #e8b45a); }
  .status { display: flex; gap: 8px; align-items: center; margin-top: 6px; min-height: 16px;
            font-size: 11px; color: var(--muted, #8b9099); }
  progress { flex: 1; height: 4px; appearance: none; -webkit-appearance: none; border: 0;
             background: var(--line, #3a3e44); border-radius: 2px; overflow: hidden; }
  progress::-webkit-progress-bar { background: var(--line, #3a3e44); }
  progress::-webkit-progress-value { background: var(--accent, #e8b45a); }
  progress[hidden] { display: none; }
  .error { color: var(--danger, #e5645a); }
  input { display: none; }
  .remove { padding: 0; width: 30px; }
  .remove[hidden] { display: none; }
  details { font-size: 11px; color: var(--accent, #e8b45a); margin-top: 4px; }
  details[hidden] { display: none; }
  summary { cursor: pointer; white-space: nowrap; overflow: hidden; text-overflow: ellipsis; }
  details ul { margin: 4px 0 0; padding-left: 16px; color: var(--muted, #8b9099); }
</style>
<div class="row">
  <select aria-label="Mesh" part="select"></select>
  <button type="button" class="remove" part="remove" title="Remove this upload" aria-label="Remove this upload" hidden>✕</button>
  <button type="button" class="upload" part="upload" title="Upload OBJ (+MTL in a zip), glTF/GLB, STL, PLY, OFF">Upload…</button>
  <input type="file" accept=".obj,.mtl,.gltf,.glb,.stl,.ply,.off,.zip">
</div>
<div class="status"><progress max="1" value="0" hidden></progress><span class="info" aria-live="polite"></span></div>
<details class="warnings" hidden><summary></summary><ul></ul></details>`);

const isUpload = (m) => m.builtin === false || !!m.uploaded;

function label(m) {
  const name = m.name || m.id;
  if (!isUpload(m)) return name;
  const tris = typeof m.triangles === "number" ? ` · ${m.triangles.toLocaleString()} tris` : "";
  return `${name}${tris} · ${String(m.id).slice(0, 6)}`;
}

export class MeshPicker extends Component {
  #meshes = [];

  constructor() {
    super(template);
    this.select = this.$("select");
    this.fileInput = this.$("input");
    this.progressEl = this.$("progress");
    this.info = this.$(".info");
    this.removeBtn = this.$(".remove");
    this.warnings = this.$(".warnings");
    this.$(".upload").addEventListener("click", () => this.fileInput.click());
    this.removeBtn.addEventListener("click", () => this.emit("mesh-remove", { id: this.select.value }));
    this.select.addEventListener("change", (e) => {
      e.stopPropagation();
      this.#describe();
      this.emit("change", { id: this.select.value });
    });
    this.fileInput.addEventListener("change", () => {
      const file = this.fileInput.files[0];
      this.fileInput.value = "";
      if (file) this.emit("mesh-file", { file });
    });
  }

  get meshes() {
    return this.#meshes;
  }

  set meshes(list) {
    const keep = this.select.value;
    this.#meshes = list;
    const builtin = list.filter((m) => !isUpload(m));
    const uploads = list.filter(isUpload);
    this.select.replaceChildren();
    const add = (parent, m) => {
      const o = document.createElement("option");
      o.value = m.id;
      o.textContent = label(m);
      parent.append(o);
    };
    if (uploads.length && builtin.length) {
      for (const [title, group] of [["Built-in", builtin], ["Uploaded", uploads]]) {
        const g = document.createElement("optgroup");
        g.label = title;
        group.forEach((m) => add(g, m));
        this.select.append(g);
      }
    } else {
      list.forEach((m) => add(this.select, m));
    }
    if (keep && list.some((m) => m.id === keep)) this.select.value = keep;
    this.#describe();
  }

  get value() {
    return this.select.value;
  }

  set value(id) {
    this.select.value = id;
    this.#describe();
  }

  set progress(fraction) {
    const on = typeof fraction === "number";
    this.progressEl.hidden = !on;
    if (on) {
      this.progressEl.value = fraction;
      this.info.classList.remove("error");
      this.info.textContent = `uploading ${Math.round(fraction * 100)}%`;
    }
  }

  set error(message) {
    this.info.classList.toggle("error", !!message);
    if (message) this.info.textContent = message;
    else this.#describe();
  }

  #describe() {
    const m = this.#meshes.find((x) => x.id === this.select.value);
    this.removeBtn.hidden = !m || !isUpload(m);
    const warnings = Array.isArray(m?.warnings) ? m.warnings : [];
    this.warnings.hidden = !warnings.length;
    if (warnings.length) {
      this.warnings.querySelector("summary").textContent =
        `⚠ ${warnings.length} warning${warnings.length > 1 ? "s" : ""}: ${warnings[0]}`;
      this.warnings.querySelector("ul").replaceChildren(...warnings.map((w) => {
        const li = document.createElement("li");
        li.textContent = w;
        return li;
      }));
    }
    if (!m) {
      this.info.textContent = "";
      return;
    }
    const bits = [];
    if (typeof m.triangles === "number") bits.push(`${m.triangles.toLocaleString()} tris`);
    if (typeof m.vertices === "number") bits.push(`${m.vertices.toLocaleString()} verts`);
    if (Array.isArray(m.materials)) bits.push(`${m.materials.length} material${m.materials.length === 1 ? "" : "s"}`);
    else if (typeof m.materials === "number") bits.push(`${m.materials} material${m.materials === 1 ? "" : "s"}`);
    if (m.format && m.format !== "builtin" && !m.builtin) bits.push(m.format.toUpperCase());
    this.info.classList.remove("error");
    this.info.textContent = bits.join(" · ");
  }
}

customElements.define("mesh-picker", MeshPicker);
