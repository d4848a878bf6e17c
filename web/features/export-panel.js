// The export panel: a format from /api/formats with its writer options (the lookup defaulting
// to the preview's), what the format keeps and loses, a file name per format, and "copy as
// curl" for the export and for the preview's render; separate as the only code that writes
// ramp files.

import { api, apiUrl, listOf } from "../api.js";
import { renderRequest } from "../render-request.js";
import { toDocument } from "../ramp-math.js";
import { $ } from "./dom.js";
import { downloadBlob, slug } from "./download.js";
import { showFieldError, toast } from "./notify.js";

// How each known writer option is asked for; any other option is a text field.
const CHOICES = {
  mapping: [["clamped", "max(N·L, 0)"], ["half_lambert", "half-Lambert"]],
  encoding: [["srgb", "sRGB"], ["linear", "linear"]],
  channels: [["4", "4 · RGBA"], ["3", "3 · RGB"]],
  channel: [["luma", "luma"], ["red", "red"]],
  alpha: [["auto", "auto"], ["always", "always"], ["never", "never"]],
};
const NUMBERS = { height: [1, 4096], width: [2, 4096] };

/** ``extension``: the format's own (GET /api/formats), unique to it, so two exports never
 * overwrite each other. */
export function fileName(rampName, format, extension) {
  return `${slug(rampName)}${extension ?? `.${format}`}`;
}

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
      formats = Object.fromEntries(listOf(await api.formats(), "formats").map((f) => [f.name, f]));
    } catch (err) {
      el.about.textContent = `Formats unavailable: ${err.message}`;
    }
  }

  function field(name, help) {
    const label = document.createElement("label");
    label.textContent = name;
    label.title = help;
    let input;
    if (CHOICES[name]) {
      input = document.createElement("select");
      for (const [v, text] of CHOICES[name]) input.append(new Option(text, v));
    } else {
      input = document.createElement("input");
      if (NUMBERS[name]) {
        input.type = "number";
        [input.min, input.max] = NUMBERS[name];
        input.step = "1";
      }
      input.placeholder = "default";
    }
    input.name = name;
    input.id = `export-opt-${name}`;
    label.append(input);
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
    const names = f ? ["width", ...Object.keys(f.options).filter((n) => n !== "width")] : [];
    el.options.replaceChildren(...names.map((n) => field(n, f.options[n] ?? "texels in the table")));
    const set = (n, v) => el.options.querySelector(`[name="${n}"]`) && (el.options.querySelector(`[name="${n}"]`).value = v);
    set("width", String(ramp.width));
    set("mapping", view.mapping);
    el.filename.textContent = fileName(ramp.name, el.format.value, f?.extension);
  }

  /** The query string's options: what was given, width only where it differs from the ramp's. */
  function options() {
    const out = { format: el.format.value };
    for (const input of el.options.querySelectorAll("[name]")) {
      const v = input.value.trim();
      if (!v || (input.name === "width" && Number(v) === store.get().ramp.width)) continue;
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
      downloadBlob(blob, fileName(doc.name, el.format.value, f?.extension));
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
  el.dialog.querySelector("form").addEventListener("submit", (e) => {
    e.preventDefault();
    download();
  });
  el.close.addEventListener("click", () => el.dialog.close());
  el.curlExport.addEventListener("click", () => {
    const { ramp } = store.get();
    const f = formats[el.format.value];
    copy(curlCommand(apiUrl(exportPath()), toDocument(ramp), fileName(ramp.name, el.format.value, f?.extension)), "the export");
  });
  el.curlRender.addEventListener("click", () => {
    const { ramp, view } = store.get();
    copy(curlCommand(apiUrl("api/render"), renderRequest(ramp, view, [512, 512]), `${slug(ramp.name)}.render.png`), "the render");
  });

  return { load };
}
