// The editor's one store: the ramp under edit (with undo/redo) and the view settings (mesh,
// light, camera, outlines), which are not part of the undo history. No DOM.
//
// A drag or a held key is one undo step: ``begin()`` at its start records where the gesture
// started, every move ``setRamp()``s without a step, and ``end()`` closes it. Each step keeps
// the selection with the ramp, so undo and redo put the selection back where it was.

import { sameDocument } from "./ramp-math.js";

const HISTORY_LIMIT = 200;

export function createStore(initial) {
  let state = { ...initial };
  const past = [];
  const future = [];
  let gesture = null; // the {ramp, selected} at the start of an open gesture
  const listeners = new Set();

  function emit(change) {
    for (const fn of listeners) fn(state, change);
  }

  const snapshot = () => ({ ramp: state.ramp, selected: state.selected });

  function pushHistory(entry) {
    past.push(entry);
    if (past.length > HISTORY_LIMIT) past.shift();
    future.length = 0;
  }

  return {
    get: () => state,

    subscribe(fn) {
      listeners.add(fn);
      return () => listeners.delete(fn);
    },

    /** Replace part of the ramp. Outside a gesture each change is its own undo step. */
    setRamp(patch, { record = true } = {}) {
      const next = { ...state.ramp, ...patch };
      const same = sameDocument(next, state.ramp);
      const ids = (r) => r.stops.map((s) => s.id).join();
      if (same && ids(next) === ids(state.ramp)) return;
      if (record && !gesture && !same) pushHistory(snapshot());
      state = { ...state, ramp: next };
      emit({ ramp: true, gesture: !!gesture });
    },

    /** Change what is selected without an undo step. */
    select(id) {
      if (state.selected === id) return;
      state = { ...state, selected: id };
      emit({ selection: true });
    },

    /** Replace part of the view settings (never recorded). */
    setView(patch) {
      state = { ...state, view: { ...state.view, ...patch } };
      emit({ view: true });
    },

    set(patch) {
      state = { ...state, ...patch };
      emit({ other: true });
    },

    begin() {
      if (!gesture) gesture = snapshot();
    },

    end() {
      if (!gesture) return;
      const start = gesture;
      gesture = null;
      if (!sameDocument(start.ramp, state.ramp)) pushHistory(start);
      emit({ ramp: true, gestureEnd: true });
    },

    get inGesture() {
      return gesture !== null;
    },

    canUndo: () => past.length > 0,
    canRedo: () => future.length > 0,

    undo() {
      if (gesture) this.end();
      if (!past.length) return false;
      future.push(snapshot());
      state = { ...state, ...past.pop() };
      emit({ ramp: true, selection: true, history: true });
      return true;
    },

    redo() {
      if (!future.length) return false;
      past.push(snapshot());
      state = { ...state, ...future.pop() };
      emit({ ramp: true, selection: true, history: true });
      return true;
    },
  };
}
