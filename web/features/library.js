// The library: save (button, Ctrl+S), list, open and delete saved ramps with this browser's edit tokens; its own server resource.

import { ApiError, api, listOf } from "../api.js";
import { toDocument } from "../ramp-math.js";
import { $ } from "./dom.js";
import { escapeHtml, libraryRow } from "./library-row.js";
import { showFieldError, toast } from "./notify.js";
import { loadTokens, saveTokens } from "./persistence.js";
import { applyDocument } from "./ramp-panel.js";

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
    exportFormat: $("#export-format"),
  };
  const tokens = loadTokens();

  async function load() {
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
    for (const item of items) {
      el.library.append(libraryRow(item, {
        current: item.id === current,
        editable: !!tokens[item.id],
        formats: el.exportFormat.options,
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
    await load();
    // Keep the keyboard where it was: on the entry that took the deleted one's place.
    const next = el.library.children[Math.min(index, el.library.children.length - 1)];
    (next?.querySelector(".open") || el.save).focus();
  }

  async function openSaved(item) {
    try {
      const body = item.doc?.stops ? item : await api.getRamp(item.id);
      const doc = body.stops ? body : body.ramp || body.document || item.doc;
      applyDocument(store, doc, { libraryId: item.id });
      load();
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
      saveTokens(tokens);
      store.set({ libraryId: rec.id });
      el.saveStatus.textContent = `saved · ${String(rec.id).slice(0, 8)}`;
      persist();
    } catch (err) {
      if (!showFieldError(err)) toast(`Save failed: ${err.message}`, { error: true, ms: 6000 });
    } finally {
      el.save.disabled = false;
      load();
    }
  }
  el.save.addEventListener("click", save);
  document.addEventListener("keydown", (e) => {
    if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === "s") {
      e.preventDefault();
      save();
    }
  });

  return { load };
}
