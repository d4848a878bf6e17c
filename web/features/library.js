// The library: Save (your own ramp; Ctrl+S), Save a copy (a new name, a new id), New, the
// unsaved mark, search, list, open, delete and the share link /?ramp=<id> (read-only until
// saved as a copy), with this browser's edit tokens; its own server resource.

import { ApiError, api, listOf } from "../api.js";
import { toDocument } from "../ramp-math.js";
import { debounce } from "../schedule.js";
import { $ } from "./dom.js";
import { loadFormats, textureChoices } from "./formats.js";
import { escapeHtml, libraryRow } from "./library-row.js";
import { showFieldError, toast } from "./notify.js";
import { DEFAULT_RAMP, loadTokens, saveTokens } from "./persistence.js";
import { applyDocument } from "./ramp-panel.js";

/** The texture-URL menu when the formats can't be fetched: the default texture. */
const PNG_ONLY = [{ value: "png", ext: "png", query: "", label: "png" }];

/** What "unsaved" compares: the ramp's document, as the library stores it. */
export const documentKey = (ramp) => JSON.stringify(toDocument(ramp));

function normalizeSaved(item) {
  const doc = item.stops ? item : item.ramp || item.document || null;
  return { id: item.id, name: item.name || doc?.name || item.id, doc, updated: item.updated_at || item.created_at };
}

export function install(store, { persist }) {
  const el = {
    save: $("#save"),
    library: $("#library"),
    saveStatus: $("#save-status"),
    libraryError: $("#library-error"),
    search: $("#library-search"),
    saveCopy: $("#save-copy"),
    newRamp: $("#new"),
    unsaved: $("#unsaved"),
    name: $("#ramp-name"),
    banner: $("#shared-banner"),
    bannerText: $("#shared-text"),
    bannerCopy: $("#banner-copy"),
    rampEdit: $("#ramp-edit"),
    dialog: $("#copy-dialog"),
    copyWhy: $("#copy-why"),
    copyName: $("#copy-name"),
    copyError: $("#copy-error"),
    copyCancel: $("#copy-cancel"),
  };
  const tokens = loadTokens();
  const mine = (id) => !!(id && tokens[id]);

  /** The unsaved mark, the read-only banner and which save buttons apply. */
  function render(state) {
    const dirty = state.savedKey !== documentKey(state.ramp);
    el.unsaved.hidden = !dirty;
    const foreign = !!state.libraryId && !mine(state.libraryId);
    el.save.title = foreign ? "Not your ramp: saving makes a copy under a new name (Ctrl+S)"
      : "Save to the library (Ctrl+S)";
    el.banner.hidden = !state.readOnly;
    el.rampEdit.inert = !!state.readOnly;
    if (state.readOnly) el.bannerText.textContent = `Shared ramp “${state.ramp.name || "untitled"}”, read-only. Save a copy to edit it.`;
    document.title = `${dirty ? "● " : ""}${state.ramp.name || "Untitled ramp"} · shade-table`;
  }

  async function load() {
    let items = [];
    try {
      items = listOf(await api.library(el.search.value.trim()), "ramps").map(normalizeSaved).filter((x) => x.id);
    } catch (err) {
      el.library.innerHTML = `<li class="empty">Library unavailable: ${escapeHtml(err.message)}</li>`;
      return;
    }
    el.library.replaceChildren();
    if (!items.length) {
      el.library.innerHTML = el.search.value.trim()
        ? `<li class="empty">No saved ramp's name contains “${escapeHtml(el.search.value.trim())}”.</li>`
        : `<li class="empty">Nothing saved yet. Save keeps the ramp here and gives it a texture URL.</li>`;
      return;
    }
    const current = store.get().libraryId;
    const formats = await loadFormats().then(textureChoices, () => PNG_ONLY);
    for (const item of items) {
      el.library.append(libraryRow(item, {
        current: item.id === current,
        editable: !!tokens[item.id],
        formats,
        onOpen: openSaved,
        onDeleteArmed: () => (el.libraryError.textContent = ""),
        onDelete: deleteSaved,
      }));
    }
  }

  function forgetToken(id) {
    delete tokens[id];
    saveTokens(tokens);
    if (store.get().libraryId === id) {
      store.set({ libraryId: null, savedKey: null, readOnly: false });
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
    await load();
    // Keep the keyboard where it was: on the entry that took the deleted one's place.
    const next = el.library.children[Math.min(index, el.library.children.length - 1)];
    (next?.querySelector(".open") || el.save).focus();
  }

  async function openSaved(item, { readOnly = false, record = true } = {}) {
    try {
      const body = item.doc?.stops ? item : await api.getRamp(item.id);
      const doc = body.stops ? body : body.ramp || body.document || item.doc;
      applyDocument(store, doc, { libraryId: item.id, record });
      store.set({ savedKey: documentKey(store.get().ramp), readOnly: readOnly && !mine(item.id) });
      load();
      return true;
    } catch (err) {
      toast(`Can't open: ${err.message}`, { error: true });
      return false;
    }
  }

  /** Open the ramp a share link names (``/?ramp=<id>``) and take the id off the address, so
   * a reload keeps this session's edits instead of opening the saved ramp again. */
  async function openFromUrl() {
    const url = new URL(location.href);
    const id = url.searchParams.get("ramp");
    if (!id) return;
    if (await openSaved({ id, name: id }, { readOnly: true, record: false })) {
      url.searchParams.delete("ramp");
      history.replaceState(null, "", url.href);
    }
  }

  async function create(doc) {
    const rec = await api.createRamp(doc);
    tokens[rec.id] = rec.edit_token;
    saveTokens(tokens);
    store.set({ libraryId: rec.id, savedKey: JSON.stringify(doc), readOnly: false });
    el.saveStatus.textContent = `saved · ${String(rec.id).slice(0, 8)}`;
    persist();
    return rec;
  }

  async function save() {
    const state = store.get();
    const id = state.libraryId;
    if (id && !mine(id)) return askCopyName();
    const doc = toDocument(state.ramp);
    el.save.disabled = true;
    try {
      if (id) {
        try {
          await api.updateRamp(id, tokens[id], doc);
          store.set({ savedKey: JSON.stringify(doc) });
          el.saveStatus.textContent = `updated · ${id.slice(0, 8)}`;
          persist();
          return;
        } catch (err) {
          if (!(err instanceof ApiError) || ![403, 404].includes(err.status)) throw err;
          // Gone or no longer ours: keep the work as a new entry rather than lose it.
        }
      }
      await create(doc);
    } catch (err) {
      if (!showFieldError(err)) toast(`Save failed: ${err.message}`, { error: true, ms: 6000 });
    } finally {
      el.save.disabled = false;
      load();
    }
  }

  // Save a copy: always a new entry under a name the dialog asks for; a ramp that isn't this
  // browser's needs a name of its own, so the copy can't pass for the original.
  let original = null;
  function askCopyName() {
    const { ramp, libraryId } = store.get();
    original = libraryId && !mine(libraryId) ? ramp.name : null;
    el.copyWhy.textContent = original !== null
      ? `“${original || "untitled"}” belongs to someone else: your copy gets a new id and needs a new name.`
      : "A new library entry with its own id and texture URL.";
    el.copyName.value = `${ramp.name || "Untitled ramp"} (copy)`;
    el.copyError.textContent = "";
    el.dialog.showModal();
    el.copyName.select();
  }
  el.dialog.querySelector("form").addEventListener("submit", async (e) => {
    e.preventDefault();
    const name = el.copyName.value.trim().slice(0, 200);
    if (!name) return (el.copyError.textContent = "The copy needs a name");
    if (original !== null && name === original.trim()) {
      el.copyError.textContent = "Give the copy a name of its own: this one is the original's";
      return;
    }
    try {
      store.setRamp({ name });
      const rec = await create(toDocument(store.get().ramp));
      el.dialog.close();
      toast(`Saved a copy: ${name}`);
      el.saveStatus.textContent = `copy saved · ${String(rec.id).slice(0, 8)}`;
    } catch (err) {
      el.copyError.textContent = `Save failed: ${err.message}`;
    } finally {
      load();
    }
  });
  el.copyCancel.addEventListener("click", () => el.dialog.close());

  function newRamp() {
    applyDocument(store, { ...DEFAULT_RAMP, name: "" });
    store.set({ savedKey: null, readOnly: false });
    el.saveStatus.textContent = "";
    load();
    el.name.focus();
  }

  el.save.addEventListener("click", save);
  el.saveCopy.addEventListener("click", askCopyName);
  el.bannerCopy.addEventListener("click", askCopyName);
  el.newRamp.addEventListener("click", newRamp);
  const search = debounce(load, 250);
  el.search.addEventListener("input", search);
  document.addEventListener("keydown", (e) => {
    if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === "s") {
      e.preventDefault();
      save();
    }
  });

  return { load, render, openFromUrl };
}
