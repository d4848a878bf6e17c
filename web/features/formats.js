// The ramp file formats as the server declares them (GET /api/formats: every format, each
// option typed with its range or choices and default), fetched once and shared by the export
// panel and the library's texture-URL menu, so neither keeps a list of its own.

import { api, listOf } from "../api.js";

let pending = null;

/** The formats, in the server's order; a failed fetch is tried again next time. */
export function loadFormats() {
  pending ??= api.formats().then((body) => listOf(body, "formats")).catch((err) => {
    pending = null;
    throw err;
  });
  return pending;
}

/** What the texture-URL menu offers: every format by name, and a format that needs a choice
 * made (a bundle's target) once per choice, its option in the query string. */
export function textureChoices(formats) {
  const out = [];
  for (const f of formats) {
    const needed = f.options.find((o) => o.required && o.type === "choice");
    if (!needed) {
      out.push({ value: f.name, ext: f.name, query: "", label: f.description });
      continue;
    }
    for (const choice of needed.choices) {
      const query = `${needed.name}=${encodeURIComponent(choice)}`;
      out.push({ value: `${f.name}?${query}`, ext: f.name, query, label: `${f.description} (${needed.name} ${choice})` });
    }
  }
  return out;
}

/** The accepted values of an option in words: "16–4096", "clamped, half_lambert". */
export function rangeText(o) {
  if (o.type === "choice") return o.choices.join(", ");
  if (o.type === "int" || o.type === "float") return `${o.min}–${o.max}${o.nullable ? " or none" : ""}`;
  if (o.type === "bool") return "on or off";
  return "text";
}

/** The default in words ("256", "the ramp's width"). */
export function defaultText(o) {
  if (o.default_text) return o.default_text;
  if (o.required) return "required";
  return o.default === null ? "none" : String(o.default);
}
