// Colour maths for the editor. No DOM: every function here is pure and runs in any JS engine.
//
// Colours travel as {r, g, b, a} with sRGB-encoded channels in [0, 1], the same encoding the
// ramp document's hex strings use (docs/DESIGN.md §2). Conversions mirror renderer/ramp/color.py so the
// bar the artist drags over matches the table the server samples.

const HEX_RE = /^#?([0-9a-f]{3,4}|[0-9a-f]{6}|[0-9a-f]{8})$/i;

/** "#rgb", "#rgba", "#rrggbb" or "#rrggbbaa" (the "#" optional) -> {r, g, b, a}, or null. */
export function parseHex(text) {
  if (typeof text !== "string") return null;
  const m = HEX_RE.exec(text.trim());
  if (!m) return null;
  let digits = m[1];
  if (digits.length <= 4) digits = [...digits].map((c) => c + c).join("");
  if (digits.length === 6) digits += "ff";
  const byte = (i) => parseInt(digits.slice(i, i + 2), 16) / 255;
  return { r: byte(0), g: byte(2), b: byte(4), a: byte(6) };
}

/** Is ``text`` a colour the ramp document accepts once normalised? */
export function isValidHex(text) {
  return parseHex(text) !== null;
}

const toByte = (v) => Math.round(Math.min(1, Math.max(0, v)) * 255);

/** {r, g, b, a} -> "#rrggbb", or "#rrggbbaa" when alpha is not opaque (or ``alpha`` is true). */
export function formatHex({ r, g, b, a = 1 }, alpha = false) {
  const parts = [r, g, b];
  if (alpha || toByte(a) !== 255) parts.push(a);
  return "#" + parts.map((v) => toByte(v).toString(16).padStart(2, "0")).join("");
}

/** Canonical lower-case "#rrggbb[aa]" for any accepted hex spelling, or null. */
export function normalizeHex(text) {
  const c = parseHex(text);
  return c ? formatHex(c) : null;
}

/** [r, g, b, a] floats (as /api/ramps/sample returns) -> {r, g, b, a}. */
export function fromArray([r, g, b, a = 1]) {
  return { r, g, b, a };
}

export function toArray({ r, g, b, a = 1 }) {
  return [r, g, b, a];
}

export function srgbToLinear(c) {
  return c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
}

export function linearToSrgb(c) {
  return c <= 0.0031308 ? c * 12.92 : 1.055 * Math.max(c, 0) ** (1 / 2.4) - 0.055;
}

/** Linear-light RGB [r, g, b] -> Oklab [L, a, b] (Björn Ottosson's matrices). */
export function linearToOklab([r, g, b]) {
  const l = Math.cbrt(0.4122214708 * r + 0.5363325363 * g + 0.0514459929 * b);
  const m = Math.cbrt(0.2119034982 * r + 0.6806995451 * g + 0.1073969566 * b);
  const s = Math.cbrt(0.0883024619 * r + 0.2817188376 * g + 0.6299787005 * b);
  return [
    0.2104542553 * l + 0.793617785 * m - 0.0040720468 * s,
    1.9779984951 * l - 2.428592205 * m + 0.4505937099 * s,
    0.0259040371 * l + 0.7827717662 * m - 0.808675766 * s,
  ];
}

/** Oklab [L, a, b] -> linear-light RGB [r, g, b]. */
export function oklabToLinear([L, a, b]) {
  const l = (L + 0.3963377774 * a + 0.2158037573 * b) ** 3;
  const m = (L - 0.1055613458 * a - 0.0638541728 * b) ** 3;
  const s = (L - 0.0894841775 * a - 1.291485548 * b) ** 3;
  return [
    4.0767416621 * l - 3.3077115913 * m + 0.2309699292 * s,
    -1.2684380046 * l + 2.6097574011 * m - 0.3413193965 * s,
    -0.0041960863 * l - 0.7034186147 * m + 1.707614701 * s,
  ];
}

/** {r, g, b} sRGB in [0, 1] -> {h: [0, 360), s: [0, 1], v: [0, 1]}. */
export function rgbToHsv({ r, g, b }) {
  const max = Math.max(r, g, b);
  const d = max - Math.min(r, g, b);
  let h = 0;
  if (d > 0) {
    if (max === r) h = ((g - b) / d) % 6;
    else if (max === g) h = (b - r) / d + 2;
    else h = (r - g) / d + 4;
    h *= 60;
    if (h < 0) h += 360;
  }
  return { h, s: max > 0 ? d / max : 0, v: max };
}

/** {h, s, v} -> {r, g, b} sRGB in [0, 1]. */
export function hsvToRgb({ h, s, v }) {
  const f = (n) => {
    const k = (n + h / 60) % 6;
    return v - v * s * Math.max(0, Math.min(k, 4 - k, 1));
  };
  return { r: f(5), g: f(3), b: f(1) };
}

/** Rec. 709 relative luminance of an sRGB colour: picks legible text on a swatch. */
export function luminance({ r, g, b }) {
  return 0.2126 * srgbToLinear(r) + 0.7152 * srgbToLinear(g) + 0.0722 * srgbToLinear(b);
}
