// The style selector: each render style (cel, halftone, hatching, textured, matcap) and its
// options, built from the server's OpenAPI schema (renderer/render/params.py's style models: kinds,
// ranges, defaults, descriptions), so no option or range is repeated here; and the matcap
// download. Separate as the only code that edits ``view.style``.

import { api } from "../api.js";
import { lightDirection } from "../render-request.js";
import { toDocument } from "../ramp-math.js";
import { $ } from "./dom.js";
import { downloadBlob } from "./download.js";
import { fileName } from "./export-panel.js";
import { patchView } from "./view-state.js";

const MATCAP_SIZE = 256;
const HEX = /^#[0-9a-fA-F]{6}([0-9a-fA-F]{2})?$/;

const deref = (schema, node) =>
  node?.$ref ? schema.components.schemas[node.$ref.split("/").pop()] : node;

/** The style models from an OpenAPI document: [{kind, description, options: {name: spec}}],
 * in the schema's order; each spec is the property's JSON schema with ``nullable`` and the
 * inner (non-null) type resolved. */
export function styleModels(schema) {
  const style = schema.components.schemas.RenderRequest.properties.style;
  return style.oneOf.map((ref) => {
    const model = deref(schema, ref);
    const options = {};
    for (const [name, prop] of Object.entries(model.properties)) {
      if (name === "kind") continue;
      const some = prop.anyOf?.filter((p) => p.type !== "null");
      const inner = some?.length === 1 ? { ...prop, ...some[0] } : prop;
      options[name] = { ...inner, nullable: !!prop.anyOf?.some((p) => p.type === "null") };
    }
    return { kind: model.properties.kind.const, description: model.description ?? "", options };
  });
}

/** A style's defaults as the request would carry them: {kind, option: default, ...}. */
export function styleDefaults(model) {
  const out = { kind: model.kind };
  for (const [name, spec] of Object.entries(model.options)) {
    if (spec.default !== undefined) out[name] = spec.default;
  }
  return out;
}

/** ``value`` for option ``spec``, or undefined when it is not one the schema allows. */
export function checkOption(spec, value) {
  if (value === null) return spec.nullable ? null : undefined;
  if (spec.type === "number" || spec.type === "integer") {
    if (typeof value !== "number" || !Number.isFinite(value)) return undefined;
    if (spec.type === "integer" && !Number.isInteger(value)) return undefined;
    if (spec.minimum !== undefined && value < spec.minimum) return undefined;
    if (spec.maximum !== undefined && value > spec.maximum) return undefined;
    return value;
  }
  if (spec.type === "boolean") return typeof value === "boolean" ? value : undefined;
  if (spec.enum) return spec.enum.includes(value) ? value : undefined;
  if (spec.pattern) return typeof value === "string" && HEX.test(value) ? value : undefined;
  return typeof value === "string" ? value : undefined;
}

/** A model's docstring as a line for people: no reST quoting or source paths, first sentence. */
export function summary(text) {
  const plain = text.replace(/\s+/g, " ").replace(/``/g, "").replace(/\s*\((renderer|server)\/[^)]*\)/g, "");
  const end = plain.search(/\.(\s|$)/);
  return end < 0 ? plain : plain.slice(0, end + 1);
}

const words = (name) => name.replace(/_/g, " ").replace(/^./, (c) => c.toUpperCase());
const colourValue = (hex) => (HEX.test(hex) ? hex.slice(0, 7) : "#000000");

export function install(store) {
  const el = {
    kind: $("#style-kind"),
    about: $("#style-about"),
    options: $("#style-options"),
    matcap: $("#matcap-download"),
    error: $("#style-error"),
  };
  let models = {};
  let shownKind = null;
  const patch = (fn) => patchView(store, fn);

  /** A saved or stale style laid over the schema: an unknown kind is cel, an unknown or
   * out-of-range option gets its default. */
  function sanitise(style) {
    const model = models[style?.kind] ?? models.cel ?? Object.values(models)[0];
    const out = styleDefaults(model);
    for (const [name, spec] of Object.entries(model.options)) {
      const v = checkOption(spec, style?.[name]);
      if (style && name in style && v !== undefined) out[name] = v;
    }
    return out;
  }

  async function load() {
    try {
      models = Object.fromEntries(styleModels(await api.openapi()).map((m) => [m.kind, m]));
    } catch (err) {
      el.error.textContent = `Styles unavailable: ${err.message}`;
      el.kind.disabled = true;
      return;
    }
    el.kind.replaceChildren(...Object.values(models).map((m) => {
      const option = new Option(m.kind, m.kind);
      option.title = m.description;
      return option;
    }));
    const style = sanitise(store.get().view.style);
    if (JSON.stringify(style) !== JSON.stringify(store.get().view.style)) patch((v) => (v.style = style));
    else render(store.get());
  }

  function control(name, spec, value) {
    const label = document.createElement("label");
    label.className = "style-opt";
    label.title = spec.description ?? "";
    label.append(words(name));
    let input;
    if (spec.enum) {
      input = document.createElement("select");
      for (const v of spec.enum) input.append(new Option(v, v));
      input.value = value;
    } else if (spec.type === "boolean") {
      input = document.createElement("input");
      input.type = "checkbox";
      input.checked = !!value;
    } else if (spec.pattern) {
      input = document.createElement("input");
      input.type = "color";
      input.value = colourValue(value);
    } else if (spec.format === "data-url") {
      // A file of the user's own (the textured style's image), sent as a data URL.
      return imageControl(name, label);
    } else {
      input = document.createElement("input");
      input.type = "number";
      if (spec.minimum !== undefined) input.min = String(spec.minimum);
      if (spec.maximum !== undefined) input.max = String(spec.maximum);
      input.step = spec.type === "integer" ? "1" : "any";
      input.value = value === null || value === undefined ? "" : String(value);
      // An empty optional number is null (hatching's cross_from: never).
      if (spec.nullable) input.placeholder = "none";
    }
    input.name = name;
    input.dataset.option = name;
    const read = () => {
      if (spec.type === "boolean") return input.checked;
      if (input.type === "number") return input.value === "" ? null : Number(input.value);
      return input.value;
    };
    const apply = () => {
      const v = checkOption(spec, read());
      const bad = v === undefined;
      input.setAttribute("aria-invalid", String(bad));
      if (bad) {
        const range = spec.minimum !== undefined ? ` from ${spec.minimum} to ${spec.maximum}` : "";
        el.error.textContent = `${words(name)}: ${input.value || "empty"} is not allowed${range}`;
        return;
      }
      el.error.textContent = "";
      patch((view) => (view.style = { ...view.style, [name]: v }));
    };
    input.addEventListener(input.tagName === "SELECT" || input.type === "checkbox" ? "change" : "input", apply);
    label.append(input);
    return label;
  }

  /** A file picker for a data-URL option, with a button that clears it. */
  function imageControl(name, label) {
    const input = document.createElement("input");
    input.type = "file";
    input.accept = "image/png,image/jpeg";
    input.name = name;
    input.dataset.option = name;
    input.dataset.kind = "file";
    const clear = document.createElement("button");
    clear.type = "button";
    clear.className = "small";
    clear.textContent = "None";
    clear.title = "back to the built-in pattern";
    input.addEventListener("change", () => {
      const file = input.files?.[0];
      if (!file) return;
      const reader = new FileReader();
      reader.onload = () => {
        el.error.textContent = "";
        patch((view) => (view.style = { ...view.style, [name]: reader.result }));
      };
      reader.onerror = () => (el.error.textContent = `${words(name)}: could not read ${file.name}`);
      reader.readAsDataURL(file);
    });
    clear.addEventListener("click", () => {
      input.value = "";
      patch((view) => (view.style = { ...view.style, [name]: null }));
    });
    label.append(input, clear);
    return label;
  }

  function render({ view }) {
    const style = view.style ?? { kind: "cel" };
    const model = models[style.kind];
    if (!model) return;
    el.kind.value = style.kind;
    el.about.textContent = summary(model.description);
    el.about.title = model.description.replace(/\s+/g, " ");
    if (shownKind === style.kind) {
      // Same controls: refresh values, except in the field being typed in.
      for (const input of el.options.querySelectorAll("[data-option]")) {
        if (document.activeElement === input || input.dataset.kind === "file") continue;
        const v = style[input.dataset.option];
        if (input.type === "checkbox") input.checked = !!v;
        else if (input.type === "color") input.value = colourValue(v);
        else input.value = v === null || v === undefined ? "" : String(v);
      }
      return;
    }
    shownKind = style.kind;
    el.error.textContent = "";
    el.options.replaceChildren(...Object.entries(model.options).map(([name, spec]) =>
      control(name, spec, style[name])));
  }

  el.kind.addEventListener("change", () => {
    const model = models[el.kind.value];
    if (model) patch((v) => (v.style = styleDefaults(model)));
  });

  /** The ramp as a sphere map for the preview's light direction (taken as view space, as the
   * matcap style takes it), from /api/ramps/export. */
  el.matcap.addEventListener("click", async () => {
    const { ramp, view } = store.get();
    const light = lightDirection(view.light.azimuth, view.light.elevation).join(",");
    const query = new URLSearchParams({ format: "matcap", size: String(MATCAP_SIZE), light, mapping: view.mapping });
    el.matcap.disabled = true;
    try {
      const { blob, filename } = await api.exportPath(`api/ramps/export?${query}`, toDocument(ramp));
      downloadBlob(blob, filename || fileName(ramp.name, "matcap", ".matcap.png"));
      el.error.textContent = "";
    } catch (err) {
      el.error.textContent = `Matcap: ${err.message}`;
    } finally {
      el.matcap.disabled = false;
    }
  });

  return { load, render };
}
