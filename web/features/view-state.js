// View settings as data (restore a saved view, patch the store's view), separate because persistence, controls and meshes share it.

import { DEFAULT_VIEW, OUTLINE_KINDS, UP_AXES } from "../render-request.js";

const clone = (x) => JSON.parse(JSON.stringify(x));

/** The default view with a saved one (possibly partial or stale) laid over it. */
export function restoreView(saved) {
  const view = clone(DEFAULT_VIEW);
  if (!saved) return view;
  for (const k of Object.keys(view)) {
    if (saved[k] === undefined) continue;
    view[k] = typeof view[k] === "object" && view[k] !== null
      ? { ...view[k], ...saved[k] } : saved[k];
  }
  for (const k of OUTLINE_KINDS) {
    view.outline[k] = { ...DEFAULT_VIEW.outline[k], ...(saved.outline?.[k] || {}) };
  }
  if (!UP_AXES.includes(view.camera.up)) view.camera.up = DEFAULT_VIEW.camera.up;
  return view;
}

/** Change a copy of the current view with ``fn`` and store it. */
export function patchView(store, fn) {
  const view = clone(store.get().view);
  fn(view);
  store.setView(view);
}
