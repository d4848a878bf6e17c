// The export panel: every format the server declares (GET /api/formats, through
// formats.js), each option's control built from its spec (a select for choices, a number field
// with its range, a checkbox, a text field), the lookup defaulting to the preview's, what the
// format keeps and loses, a file name per format, and "copy as curl" for the export and for
// the preview's render; separate as the only code that writes ramp files.

import { api, apiUrl } from "../api.js";
import { renderRequest } from "../render-request.js";
import { toDocument } from "../ramp-math.js";
import { $ } from "./dom.js";
import { downloadBlob, slug } from "./download.js";
import { defaultText, loadFormats, rangeText } from "./formats.js";
import { showFieldError, toast } from "./notify.js";

// A nullable whole number with at most this many values is a select ("none" among them).
const SMALL_RANGE = 16;

/** ``extension``: the format's own (GET /api/formats), unique to it, so two exports never
 * overwrite each other. */
export function fileName(rampName, format, extension) {
  return `${slug(rampName)}${extension ?? `.${format}`}`;
}

const range = (lo, hi) => Array.from({ length: hi - lo + 1 }, (_, i) => String(lo + i));

const shellQuote = (s) => `'${String(s).replace(/'/g, `'\\''`)}'`;

/** A POST of ``body`` as JSON to ``url`` as a curl command line, its output saved to ``out``. */
export function curlCommand(url, body, out) {
  return `curl -sS -X POST ${shellQuote(url)} -H 'Content-Type: application/json' ` +
    `-d ${shellQuote(JSON.stringify(body))} -o ${shellQuote(out)}`;
}

export function install(store) {
  const el = {
    open: $("#export"),
    dialog: $("#export-dialog"),
    format: $("#export-format"),
    about: $("#export-about"),
    loss: $("#export-loss"),
    options: $("#export-options"),
    filename: $("#export-filename"),
    error: $("#export-error"),
    download: $("#export-download"),
    close: $("#export-close"),
    curlExport: $("#curl-export"),
    curlRender: $("#curl-render"),
  };
  let formats = {};

  async function load() {
    try {
      const list = await loadFormats();
      formats = Object.fromEntries(list.map((f) => [f.name, f]));
      const chosen = el.format.value || "json";
      el.format.replaceChildren(...list.map((f) => {
        const opt = new Option(`${f.name} · ${f.extension}`, f.name);
        opt.title = f.description;
        return opt;
      }));
      el.format.value = formats[chosen] ? chosen : list[0]?.name;
    } catch (err) {
      el.about.textContent = `Formats unavailable: ${err.message}`;
    }
  }

  /** One option's control, from its spec; ``value`` "" means the option's default. */
  function control(o) {
    let input;
    if (o.type === "choice" || (o.type === "int" && o.nullable && o.max - o.min < SMALL_RANGE)) {
      input = document.createElement("select");
      const values = o.type === "choice" ? o.choices : ["none", ...range(o.min, o.max)];
      for (const v of values) input.append(new Option(v, v));
      input.value = o.default === null ? (o.required ? values[0] : "none") : String(o.default);
    } else if (o.type === "bool") {
      input = document.createElement("input");
      input.type = "checkbox";
      input.checked = !!o.default;
    } else {
      input = document.createElement("input");
      if (o.type === "int" || o.type === "float") {
        input.type = "number";
        input.min = o.min;
        input.max = o.max;
        input.step = o.type === "int" ? "1" : "any";
      } else {
        input.maxLength = 200;
        input.spellcheck = false;
      }
      input.placeholder = defaultText(o);
    }
    input.name = o.name;
    input.id = `export-opt-${o.name}`;
    input.dataset.default = o.default === null ? "" : String(o.default);
    input.dataset.required = o.required ? "true" : "";
    return input;
  }

  function field(o) {
    const label = document.createElement("label");
    label.title = o.description + (o.cost ? ` (${o.cost})` : "");
    const name = document.createElement("span");
    name.textContent = o.name;
    const hint = document.createElement("small");
    hint.className = "muted";
    hint.textContent = `${rangeText(o)} · ${o.default_text || o.required ? defaultText(o) : `default ${defaultText(o)}`}`;
    label.append(name, control(o), hint);
    return label;
  }

  /** The chosen format's options, fresh: width is the ramp's, mapping the preview's. */
  function showFormat() {
    const f = formats[el.format.value];
    const { ramp, view } = store.get();
    el.error.textContent = "";
    el.about.textContent = f?.description ?? "";
    el.loss.textContent = f ? (f.lossy ? `Loses: ${f.lossy}` : "Keeps the table exactly (floats, every texel).") : "";
    el.loss.classList.toggle("lossless", !!f && !f.lossy);
    el.options.replaceChildren(...(f?.options ?? []).map(field));
    const set = (n, v) => {
      const input = el.options.querySelector(`[name="${n}"]`);
      if (input) input.value = v;
    };
    set("width", String(ramp.width));
    set("mapping", view.mapping);
    el.filename.textContent = fileName(ramp.name, el.format.value, extensionOf(f));
  }

  /** The file's ending: the format's, or the one its choices give (a bundle's ".godot.zip"). */
  function extensionOf(f) {
    if (!f || f.extensions.length < 2) return f?.extension;
    const needed = f.options.find((o) => o.required && o.type === "choice");
    const chosen = needed && el.options.querySelector(`[name="${needed.name}"]`)?.value;
    return f.extensions[needed?.choices.indexOf(chosen)] ?? f.extension;
  }

  /** The query string's options: what differs from each option's default (a required one
   * always), width only where it differs from the ramp's. */
  function options() {
    const out = { format: el.format.value };
    for (const input of el.options.querySelectorAll("[name]")) {
      const v = input.type === "checkbox" ? String(input.checked) : input.value.trim();
      if (!input.dataset.required && (!v || v === input.dataset.default)) continue;
      if (input.name === "width" && Number(v) === store.get().ramp.width) continue;
      out[input.name] = v;
    }
    return out;
  }

  const exportPath = () => `api/ramps/export?${new URLSearchParams(options())}`;

  async function download() {
    const doc = toDocument(store.get().ramp);
    const f = formats[el.format.value];
    el.download.disabled = true;
    el.error.textContent = "";
    try {
      const { blob } = await api.exportPath(exportPath(), doc);
      downloadBlob(blob, fileName(doc.name, el.format.value, extensionOf(f)));
    } catch (err) {
      el.error.textContent = err.field ? `${err.field}: ${err.message}` : err.message;
      showFieldError(err);
    } finally {
      el.download.disabled = false;
    }
  }

  async function copy(text, what) {
    try {
      await navigator.clipboard.writeText(text);
      toast(`Copied ${what} as a curl command`);
    } catch {
      el.error.textContent = "";
      window.prompt(`Copy ${what}:`, text);
    }
  }

  el.open.addEventListener("click", async () => {
    if (!Object.keys(formats).length) await load();
    showFormat();
    el.dialog.showModal();
  });
  el.format.addEventListener("change", showFormat);
  el.options.addEventListener("change", () => {
    el.filename.textContent = fileName(store.get().ramp.name, el.format.value, extensionOf(formats[el.format.value]));
  });
  el.dialog.querySelector("form").addEventListener("submit", (e) => {
    e.preventDefault();
    download();
  });
  el.close.addEventListener("click", () => el.dialog.close());
  el.curlExport.addEventListener("click", () => {
    const { ramp } = store.get();
    const f = formats[el.format.value];
    copy(curlCommand(apiUrl(exportPath()), toDocument(ramp), fileName(ramp.name, el.format.value, extensionOf(f))), "the export");
  });
  el.curlRender.addEventListener("click", () => {
    const { ramp, view } = store.get();
    copy(curlCommand(apiUrl("api/render"), renderRequest(ramp, view, [512, 512]), `${slug(ramp.name)}.render.png`), "the render");
  });

  return { load };
}
