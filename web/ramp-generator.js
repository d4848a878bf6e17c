// The ramp generator: Intel's and Toony Colors' parameters (number of bands, threshold,
// softness, shadow and lit colours, highlight size and brightness) -> a ramp document's stops
// and interpolation. No DOM.
//
// Band k of n (0 = shadow) is the sRGB mix shadow→lit at k / (n - 1). The first lit band starts
// at the threshold; the others split what is left up to the highlight evenly. A highlight of
// size h > 0 is one more band over [1 - h, 1], lit mixed towards white by its brightness.
// Softness 0 gives hard bands (constant); above 0 each edge is a linear blend over that share
// of the narrowest band.

import { clamp } from "./ramp-math.js";
import { parseHex } from "./color.js";

export const GENERATOR_DEFAULTS = Object.freeze({
  bands: 3,
  threshold: 0.4,
  softness: 0,
  shadow: "#3b3d52",
  lit: "#ffffff",
  highlightSize: 0,
  highlightBrightness: 0.5,
});

export const GENERATOR_LIMITS = Object.freeze({
  bands: [2, 8],
  threshold: [0.01, 0.99],
  softness: [0, 1],
  highlightSize: [0, 0.5],
  highlightBrightness: [0, 1],
});

const round = (x) => Math.round(x * 1e4) / 1e4;
const hex2 = (v) => Math.round(clamp(v, 0, 1) * 255).toString(16).padStart(2, "0");

/** ``a`` and ``b`` (#rrggbb) mixed in sRGB, ``t`` of the way to ``b``. */
export function mixHex(a, b, t) {
  const p = parseHex(a);
  const q = parseHex(b);
  return `#${["r", "g", "b"].map((k) => hex2(p[k] + (q[k] - p[k]) * t)).join("")}`;
}

/** Generator parameters -> {stops: [{position, color}], interpolation}. */
export function generateRamp(params) {
  const p = { ...GENERATOR_DEFAULTS, ...params };
  const n = Math.round(clamp(p.bands, ...GENERATOR_LIMITS.bands));
  const h = clamp(p.highlightSize, ...GENERATOR_LIMITS.highlightSize);
  const highlight = h > 0 && p.highlightBrightness > 0;
  const end = highlight ? 1 - h : 1;
  const t = clamp(p.threshold, GENERATOR_LIMITS.threshold[0], Math.min(GENERATOR_LIMITS.threshold[1], end - 0.01));
  const colours = Array.from({ length: n }, (_, k) => mixHex(p.shadow, p.lit, k / (n - 1)));
  const edges = Array.from({ length: n - 1 }, (_, k) => t + (k * (end - t)) / (n - 1));
  if (highlight) {
    colours.push(mixHex(p.lit, "#ffffff", clamp(p.highlightBrightness, 0, 1)));
    edges.push(end);
  }
  const soft = clamp(p.softness, ...GENERATOR_LIMITS.softness);
  if (soft === 0) {
    return {
      interpolation: "constant",
      stops: colours.map((color, k) => ({ position: k === 0 ? 0 : round(edges[k - 1]), color })),
    };
  }
  const bounds = [0, ...edges, 1];
  const narrowest = Math.min(...bounds.slice(1).map((b, k) => b - bounds[k]));
  const half = (soft * narrowest) / 2;
  const stops = [{ position: 0, color: colours[0] }];
  edges.forEach((e, k) => {
    stops.push({ position: round(e - half), color: colours[k] });
    stops.push({ position: round(e + half), color: colours[k + 1] });
  });
  stops.push({ position: 1, color: colours.at(-1) });
  return { interpolation: "linear", stops };
}
