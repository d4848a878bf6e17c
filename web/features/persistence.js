// localStorage for the session and edit tokens, separate so storage keys and failure handling live in one place.

import { fromDocument, toDocument } from "../ramp-math.js";
import { debounce } from "../schedule.js";
import { restoreView } from "./view-state.js";

const SESSION_KEY = "shade-table.session";
const TOKENS_KEY = "shade-table.tokens";

export const DEFAULT_RAMP = {
  name: "Lander two-tone",
  stops: [{ position: 0, color: "#66667f" }, { position: 0.375, color: "#ffffff" }],
  interpolation: "constant",
  color_space: "srgb",
  width: 32,
};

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

/** The store's first state: the saved session, or the default ramp and view. */
export function initialState() {
  const saved = readJSON(SESSION_KEY, null);
  let ramp;
  try {
    ramp = fromDocument(saved?.ramp?.stops?.length ? saved.ramp : DEFAULT_RAMP);
  } catch {
    ramp = fromDocument(DEFAULT_RAMP);
  }
  return { ramp, selected: ramp.stops[ramp.stops.length - 1].id, view: restoreView(saved?.view),
           libraryId: saved?.libraryId ?? null, savedKey: saved?.savedKey ?? null,
           readOnly: !!saved?.readOnly, prefs: restorePrefs(saved?.prefs) };
}

/** The editor's own settings (not part of the render request), kept with the session. */
function restorePrefs(saved) {
  return { snapTexels: saved?.snapTexels === true };
}

/** Library id → edit token, for the ramps this browser saved. */
export const loadTokens = () => readJSON(TOKENS_KEY, {});
export const saveTokens = (tokens) => writeJSON(TOKENS_KEY, tokens);

export function install(store) {
  function persist() {
    const s = store.get();
    writeJSON(SESSION_KEY, { ramp: toDocument(s.ramp), view: s.view, libraryId: s.libraryId,
                             savedKey: s.savedKey, readOnly: s.readOnly, prefs: s.prefs });
  }
  return { persist, persistSoon: debounce(persist, 300) };
}
