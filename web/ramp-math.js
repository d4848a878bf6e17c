// Ramp maths for the editor: stop lists, clamping, keyboard steps and a sampler that mirrors
// renderer/ramp/model.py (docs/DESIGN.md §2). No DOM.
//
// In the editor a stop is {id, position, color} with ``color`` a canonical hex string. The id
// only gives a stop an identity while it is dragged past its neighbours; ``toDocument`` drops
// it, because the server rejects keys it does not know.

import {
  linearToOklab,
  linearToSrgb,
  normalizeHex,
  oklabToLinear,
  parseHex,
  srgbToLinear,
} from "./color.js";

export const INTERPOLATIONS = ["constant", "linear", "smooth", "cubic"];
export const COLOR_SPACES = ["srgb", "linear", "oklab"];
export const MIN_WIDTH = 2;
export const MAX_WIDTH = 4096;
export const DEFAULT_WIDTH = 32;
export const MAX_STOPS = 256;

export function clamp(x, lo, hi) {
  return Math.min(hi, Math.max(lo, x));
}

/** A position in [0, 1], rounded so that keyboard steps don't accumulate float noise. */
export function clampPosition(p) {
  if (!Number.isFinite(p)) return 0;
  return Math.round(clamp(p, 0, 1) * 1e6) / 1e6;
}

/** A whole texel count in [2, 4096]; anything unparseable is null (the field shows an error). */
export function parseWidth(value) {
  const n = typeof value === "number" ? value : Number(String(value).trim());
  if (!Number.isFinite(n) || !Number.isInteger(n) || String(value).trim() === "") return null;
  if (n < MIN_WIDTH || n > MAX_WIDTH) return null;
  return n;
}

let nextId = 1;
export function newStopId() {
  return `s${nextId++}`;
}

/** Sort by position, stably: stops sharing a position keep their order (the later one wins). */
export function sortStops(stops) {
  return stops
    .map((s, i) => [s, i])
    .sort((a, b) => a[0].position - b[0].position || a[1] - b[1])
    .map(([s]) => s);
}

/** A ramp document (from the server, a preset or an import) -> the editor's ramp. */
export function fromDocument(doc) {
  const stops = (doc.stops || []).map((s) => ({
    id: newStopId(),
    // Kept exact (no rounding): a preset or an import must sample to its own table.
    position: Number.isFinite(Number(s.position)) ? clamp(Number(s.position), 0, 1) : 0,
    color: normalizeHex(s.color) || "#000000",
  }));
  return {
    name: typeof doc.name === "string" ? doc.name : "",
    stops: sortStops(stops),
    interpolation: INTERPOLATIONS.includes(doc.interpolation) ? doc.interpolation : "constant",
    color_space: COLOR_SPACES.includes(doc.color_space) ? doc.color_space : "srgb",
    width: parseWidth(doc.width) ?? DEFAULT_WIDTH,
  };
}

/** The editor's ramp -> the JSON document of docs/DESIGN.md §2 (what the API takes). */
export function toDocument(ramp) {
  return {
    name: ramp.name || "",
    stops: sortStops(ramp.stops).map((s) => ({ position: s.position, color: s.color })),
    interpolation: ramp.interpolation,
    color_space: ramp.color_space,
    width: ramp.width,
  };
}

/** A new stop list with a stop at ``position``; returns {stops, id}. */
export function insertStop(stops, position, color) {
  if (stops.length >= MAX_STOPS) return { stops, id: null };
  const stop = { id: newStopId(), position: clampPosition(position), color: normalizeHex(color) };
  // Placed after any stop at the same position, so the new colour wins there.
  return { stops: sortStops([...stops, stop]), id: stop.id };
}

/** Remove a stop by id; the last stop stays (a ramp needs one). Returns {stops, id} with the
 * id of the neighbour to select next. */
export function removeStop(stops, id) {
  const i = stops.findIndex((s) => s.id === id);
  if (i < 0 || stops.length <= 1) return { stops, id };
  const rest = stops.filter((s) => s.id !== id);
  return { stops: rest, id: rest[Math.min(i, rest.length - 1)].id };
}

/** Move a stop by id to ``position`` (clamped), re-sorting; the id keeps the identity. */
export function moveStop(stops, id, position) {
  const p = clampPosition(position);
  const moved = stops.map((s) => (s.id === id ? { ...s, position: p } : s));
  // Stable: a stop dropped onto a neighbour's position keeps its old order there.
  return sortStops(moved);
}

export function recolorStop(stops, id, color) {
  const hex = normalizeHex(color);
  if (!hex) return stops;
  return stops.map((s) => (s.id === id ? { ...s, color: hex } : s));
}

/** The arrow-key step: one texel (so a constant band edge moves by exactly one texel), but
 * never finer than 0.01 on wide tables; Shift steps ten of them. */
export function keyStep(width, large = false) {
  const step = Math.max(1 / width, 0.01);
  return large ? 10 * step : step;
}

/** The texel edge k / W nearest ``position``: a stop there starts its band at texel k (the
 * edge lies halfway between two centres, so float noise can't push it over one). */
export function snapToEdge(position, width) {
  return clampPosition(Math.round(clamp(position, 0, 1) * width) / width);
}

/** The position for a key on a focused stop, or null if the key is not a slider key. */
export function positionForKey(key, position, width, shift = false) {
  const step = keyStep(width, shift);
  switch (key) {
    case "ArrowRight":
    case "ArrowUp":
      return clampPosition(position + step);
    case "ArrowLeft":
    case "ArrowDown":
      return clampPosition(position - step);
    case "PageUp":
      return clampPosition(position + keyStep(width, true));
    case "PageDown":
      return clampPosition(position - keyStep(width, true));
    case "Home":
      return 0;
    case "End":
      return 1;
    default:
      return null;
  }
}

/** Where a new stop goes for the "add" key: halfway between the stop ``id`` and its right
 * neighbour (its left one for the last stop; the middle of the free side for a lone stop). */
export function midpointBeside(stops, id) {
  const sorted = sortStops(stops);
  const i = sorted.findIndex((s) => s.id === id);
  if (i < 0) return null;
  const here = sorted[i].position;
  const other = sorted[i + 1]?.position ?? sorted[i - 1]?.position ?? (here < 0.5 ? 1 : 0);
  return clampPosition((here + other) / 2);
}

/** The first texel whose centre (i + ½) / W a stop at ``position`` reaches (the sampler takes
 * a stop from u >= its position on); ``width`` when no centre is at or after it. */
export function firstTexelAt(position, width) {
  let i = Math.max(0, Math.ceil(position * width - 0.5));
  // Float noise at an exact centre: step to the true first centre at or after the position.
  while (i > 0 && (i - 0.5) / width >= position) i--;
  while (i < width && (i + 0.5) / width < position) i++;
  return i;
}

/** Each stop's band in the table (in stop order): {id, start, end} texels [start, end),
 * empty (start === end) where no texel centre falls between it and the next stop, so the
 * table never shows it. Only constant ramps drop stops that way: interpolation still blends
 * a stop between two centres into its neighbours. */
export function stopBands(ramp) {
  const stops = sortStops(ramp.stops);
  const starts = stops.map((s, i) => (i === 0 ? 0 : firstTexelAt(s.position, ramp.width)));
  return stops.map((s, i) => {
    const start = starts[i];
    const end = i + 1 < stops.length ? Math.max(start, starts[i + 1]) : ramp.width;
    return { id: s.id, start, end, shown: ramp.interpolation !== "constant" || end > start };
  });
}

/** Which texel a u in [0, 1] falls in at width W (u = 1 is the last texel). */
export function texelIndex(u, width) {
  return clamp(Math.floor(u * width), 0, width - 1);
}

function toSpace(c, space) {
  if (space === "srgb") return c.slice(0, 3);
  const lin = c.slice(0, 3).map(srgbToLinear);
  return space === "oklab" ? linearToOklab(lin) : lin;
}

function fromSpace(v, space) {
  if (space === "srgb") return v;
  const lin = space === "oklab" ? oklabToLinear(v) : v;
  return lin.map(linearToSrgb);
}

/** The ramp at one u: [r, g, b, a] sRGB-encoded, as renderer.ramp.model.evaluate computes it. */
export function evaluate(ramp, u) {
  const stops = sortStops(ramp.stops);
  const colors = stops.map((s) => {
    const c = parseHex(s.color);
    return [c.r, c.g, c.b, c.a];
  });
  const pos = stops.map((s) => s.position);
  let after = 0; // stops at or before u: at a shared position the later stop wins
  while (after < pos.length && pos[after] <= u) after++;
  if (ramp.interpolation === "constant" || pos.length === 1) {
    return colors[clamp(after - 1, 0, colors.length - 1)].slice();
  }
  if (after === 0) return colors[0].slice();
  if (after === pos.length) return colors[colors.length - 1].slice();
  const left = after - 1;
  const right = after;
  const span = pos[right] - pos[left];
  let t = span > 0 ? clamp((u - pos[left]) / span, 0, 1) : 1;
  const space = ramp.color_space;
  const P = (i) => {
    const c = colors[clamp(i, 0, colors.length - 1)];
    return [...toSpace(c, space), c[3]];
  };
  let mixed;
  if (ramp.interpolation === "cubic") {
    const [p0, p1, p2, p3] = [P(left - 1), P(left), P(right), P(right + 1)];
    mixed = p1.map(
      (_, k) =>
        0.5 *
        (2 * p1[k] +
          (p2[k] - p0[k]) * t +
          (2 * p0[k] - 5 * p1[k] + 4 * p2[k] - p3[k]) * t * t +
          (3 * p1[k] - p0[k] - 3 * p2[k] + p3[k]) * t * t * t),
    );
  } else {
    if (ramp.interpolation === "smooth") t = t * t * (3 - 2 * t);
    const a = P(left);
    const b = P(right);
    mixed = a.map((v, k) => v + (b[k] - v) * t);
  }
  const rgb = fromSpace(mixed.slice(0, 3), space);
  return [...rgb, mixed[3]].map((v) => clamp(v, 0, 1));
}

/** The shade table: W texels, texel i sampled at its centre u = (i + 0.5) / W. */
export function sample(ramp, width = ramp.width) {
  const out = [];
  for (let i = 0; i < width; i++) out.push(evaluate(ramp, (i + 0.5) / width));
  return out;
}

/** Two ramps' documents are the same edit (for skipping no-op history entries). */
export function sameDocument(a, b) {
  return JSON.stringify(toDocument(a)) === JSON.stringify(toDocument(b));
}

/** The ramp read backwards (u -> 1 - u), as a new stop list. A constant ramp holds each colour
 * from its stop to the next, so its bands are mirrored (a stop per band at the band's mirrored
 * start); an interpolated ramp's stops are mirrored in place. */
export function reverseStops(stops, interpolation) {
  const sorted = sortStops(stops);
  if (interpolation !== "constant") {
    return sortStops(sorted.map((s) => ({ ...s, position: clampPosition(1 - s.position) })).reverse());
  }
  const next = (i) => sorted[i + 1]?.position ?? 1;
  return sortStops(sorted.map((s, i) => ({ ...s, position: clampPosition(1 - next(i)) })).reverse());
}

/** The same colours at even spacing: equal bands for a constant ramp (stops at i / n), the
 * ends pinned to 0 and 1 otherwise (i / (n - 1)). */
export function distributeStops(stops, interpolation) {
  const sorted = sortStops(stops);
  const n = sorted.length;
  const at = (i) => (interpolation === "constant" ? i / n : n > 1 ? i / (n - 1) : 0);
  return sorted.map((s, i) => ({ ...s, position: Math.round(at(i) * 1e6) / 1e6 }));
}

/** A copy of stop ``id`` halfway to its neighbour (``midpointBeside``); returns {stops, id}. */
export function duplicateStop(stops, id) {
  const stop = stops.find((s) => s.id === id);
  const at = stop && midpointBeside(stops, id);
  if (!stop || at === null) return { stops, id: null };
  return insertStop(stops, at, stop.color);
}
