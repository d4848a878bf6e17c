// Pointer drags for the editor's components: capture the pointer on a press, follow that one
// pointer, and end exactly once however the gesture stops (release, cancel, lost capture).

/**
 * Make presses on ``el`` drags.
 *
 * ``start(e)`` runs on a press with one of ``buttons`` (default: the primary one) and returns
 * the drag's state, or ``null``/``false`` to leave the press alone; the press's default action
 * (text selection, focus moves, the context menu's drag) is prevented for a drag.
 * ``move(e, state)`` runs for each move of that pointer, ``end(e, state)`` once when the drag
 * stops. Returns ``{active}``: whether a drag is under way.
 */
export function pointerDrag(el, { start, move = () => {}, end = () => {}, buttons = [0] }) {
  let drag = null; // {pointer, state}

  el.addEventListener("pointerdown", (e) => {
    if (drag || !buttons.includes(e.button)) return;
    const state = start(e);
    if (state === null || state === false || state === undefined) return;
    e.preventDefault();
    drag = { pointer: e.pointerId, state };
    el.setPointerCapture(e.pointerId);
  });
  el.addEventListener("pointermove", (e) => {
    if (drag?.pointer === e.pointerId) move(e, drag.state);
  });
  const finish = (e) => {
    if (drag?.pointer !== e.pointerId) return;
    const { state } = drag;
    drag = null;
    if (el.hasPointerCapture(e.pointerId)) el.releasePointerCapture(e.pointerId);
    end(e, state);
  };
  for (const type of ["pointerup", "pointercancel", "lostpointercapture"]) {
    el.addEventListener(type, finish);
  }
  return {
    get active() {
      return drag !== null;
    },
  };
}
