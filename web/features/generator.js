// The ramp generator dialog (bands, threshold, softness, shadow and lit colours, highlight)
// and the stop tools (reverse, distribute evenly, duplicate stop); separate as the code that
// rewrites the whole stop list at once.
//
// The generator is live: while it is open every change replaces the ramp without an undo
// step (one gesture), Apply closes it as one undo step and Cancel puts the ramp back.

import { GENERATOR_DEFAULTS, GENERATOR_LIMITS, generateRamp } from "../ramp-generator.js";
import { distributeStops, duplicateStop, fromDocument, reverseStops, sortStops } from "../ramp-math.js";
import { $ } from "./dom.js";
import { gradientCss } from "./library-row.js";
import { toast } from "./notify.js";

const FIELDS = ["bands", "threshold", "softness", "shadow", "lit", "highlightSize", "highlightBrightness"];

export function install(store) {
  const el = {
    open: $("#generate"),
    dialog: $("#generator-dialog"),
    chip: $("#gen-chip"),
    apply: $("#gen-apply"),
    cancel: $("#gen-cancel"),
    reverse: $("#stops-reverse"),
    distribute: $("#stops-distribute"),
    duplicate: $("#stop-duplicate"),
  };
  const input = Object.fromEntries(FIELDS.map((f) => [f, $(`#gen-${f}`)]));
  let before = null; // the ramp when the dialog opened, for Cancel

  for (const [name, [lo, hi]] of Object.entries(GENERATOR_LIMITS)) {
    input[name].min = String(lo);
    input[name].max = String(hi);
  }

  function read() {
    const p = {};
    for (const f of FIELDS) p[f] = input[f].type === "color" ? input[f].value : Number(input[f].value);
    return p;
  }

  function show(params) {
    for (const f of FIELDS) {
      const out = input[f].nextElementSibling;
      if (out?.tagName === "OUTPUT") out.textContent = f === "bands" ? String(params[f]) : Number(params[f]).toFixed(2);
    }
  }

  function generate() {
    const params = read();
    show(params);
    const { stops, interpolation } = generateRamp(params);
    el.chip.style.background = gradientCss({ stops, interpolation });
    const ramp = fromDocument({ ...store.get().ramp, stops, interpolation });
    store.setRamp({ stops: ramp.stops, interpolation });
    store.select(ramp.stops.at(-1).id);
  }

  el.open.addEventListener("click", () => {
    const { ramp } = store.get();
    const sorted = sortStops(ramp.stops);
    // Start from the ramp's own ends: its darkest band and its lit one.
    input.shadow.value = sorted[0].color.slice(0, 7);
    input.lit.value = sorted.at(-1).color.slice(0, 7);
    before = { stops: ramp.stops, interpolation: ramp.interpolation };
    store.begin();
    el.dialog.showModal();
    generate();
  });
  for (const f of FIELDS) input[f].addEventListener("input", generate);

  function close(keep) {
    if (!el.dialog.open) return;
    if (!keep && before) store.setRamp(before);
    before = null;
    store.end();
    el.dialog.close();
  }
  el.apply.addEventListener("click", (e) => {
    e.preventDefault();
    close(true);
  });
  el.cancel.addEventListener("click", () => close(false));
  el.dialog.addEventListener("cancel", (e) => {
    e.preventDefault(); // Escape: put the ramp back, then close
    close(false);
  });

  for (const f of FIELDS) input[f].value = String(GENERATOR_DEFAULTS[f]);

  el.reverse.addEventListener("click", () => {
    const { ramp } = store.get();
    store.setRamp({ stops: reverseStops(ramp.stops, ramp.interpolation) });
  });
  el.distribute.addEventListener("click", () => {
    const { ramp } = store.get();
    store.setRamp({ stops: distributeStops(ramp.stops, ramp.interpolation) });
  });
  el.duplicate.addEventListener("click", () => {
    const { ramp, selected } = store.get();
    const { stops, id } = duplicateStop(ramp.stops, selected);
    if (!id) return toast("A ramp holds at most 256 stops", { error: true });
    store.setRamp({ stops });
    store.select(id);
  });
}
