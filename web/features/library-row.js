// Builds one saved ramp's library row (chip, share URL, two-press delete), separate so the library logic stays free of DOM building.

import { shareUrl, textureUrl } from "../api.js";
import { formatHex } from "../color.js";
import { evaluate, fromDocument } from "../ramp-math.js";
import { toast } from "./notify.js";

const CONFIRM_MS = 4000; // how long a "Delete?" waits for its second press

const ICON_LINK = `<svg viewBox="0 0 16 16" aria-hidden="true"><path d="M6.5 9.5l3-3"/>
  <path d="M7.5 4.5l1-1a2.8 2.8 0 0 1 4 4l-1 1"/><path d="M8.5 11.5l-1 1a2.8 2.8 0 0 1-4-4l1-1"/></svg>`;
const ICON_TRASH = `<svg viewBox="0 0 16 16" aria-hidden="true"><path d="M3 4.5h10"/>
  <path d="M6.5 4.5V3h3v1.5"/><path d="M4.5 4.5l.6 8.5h5.8l.6-8.5"/></svg>`;

export function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}

/** A ramp document as a CSS gradient, for the chips and swatches. */
export function gradientCss(doc) {
  try {
    const ramp = fromDocument(doc);
    const n = 24;
    const cols = [];
    for (let i = 0; i < n; i++) {
      const [r, g, b] = evaluate(ramp, (i + 0.5) / n);
      const hex = formatHex({ r, g, b });
      cols.push(`${hex} ${(i / n) * 100}% ${((i + 1) / n) * 100}%`);
    }
    return `linear-gradient(90deg, ${cols.join(", ")})`;
  } catch {
    return "none";
  }
}

/** One saved ramp: open it, copy its texture URL, and (when ``editable``, i.e. this browser
 * holds its token) delete it. ``formats``: the texture-URL menu's entries (formats.js
 * ``textureChoices``: every format the server declares), offered for the URL. */
export function libraryRow(item, { current, editable, formats, onOpen, onDeleteArmed, onDelete }) {
  const li = document.createElement("li");
  li.dataset.id = item.id;
  if (current) li.setAttribute("aria-current", "true");
  const mine = editable ? "editable" : "read-only";
  const name = escapeHtml(item.name);
  const shareId = `share-${item.id}`;
  li.innerHTML = `<div class="row">
      <button type="button" class="open" title="Open ${name} (${mine})">
        <span class="chip"></span><span class="title"></span><span class="meta"></span></button>
      <button type="button" class="act link" title="Copy texture URL" aria-label="Copy texture URL of ${name}"
        aria-expanded="false" aria-controls="${escapeHtml(shareId)}">${ICON_LINK}</button>
    </div>
    <div class="share" id="${escapeHtml(shareId)}" role="group" aria-label="Texture URL of ${name}" hidden>
      <select class="fmt" aria-label="Texture format"></select>
      <input class="url" readonly aria-label="Texture URL" spellcheck="false">
      <button type="button" class="copy">Copy</button>
      <button type="button" class="close" aria-label="Close" title="Close (Esc)">✕</button>
      <span class="muted">editor</span>
      <input class="share-link" readonly aria-label="Share link" spellcheck="false"
        title="Opens the editor on this ramp (read-only until saved as a copy)">
      <button type="button" class="copy-link">Copy</button>
    </div>`;
  li.querySelector(".chip").style.background = item.doc ? gradientCss(item.doc) : "#333";
  li.querySelector(".title").textContent = item.name;
  li.querySelector(".meta").textContent = editable ? "✎" : "";
  li.querySelector(".open").addEventListener("click", () => onOpen(item));

  // Copy texture URL: the row button copies the .png URL and shows the field, where any
  // format can be picked (e.g. .tres for Godot, a bundle for Unity) and copied.
  const link = li.querySelector(".link");
  const share = li.querySelector(".share");
  const fmt = share.querySelector(".fmt");
  const url = share.querySelector(".url");
  const byValue = new Map(formats.map((o) => [o.value, o]));
  for (const o of formats) {
    const opt = new Option(`.${o.value}`, o.value);
    opt.title = o.label;
    fmt.append(opt);
  }
  fmt.value = "png";
  const sync = () => {
    const o = byValue.get(fmt.value) ?? { ext: "png", query: "" };
    url.value = textureUrl(item.id, o.ext, o.query);
  };
  sync();
  const page = share.querySelector(".share-link");
  page.value = shareUrl(item.id);
  share.querySelector(".copy-link").addEventListener("click", () => copyUrl(page, "share link"));
  const closeShare = () => {
    share.hidden = true;
    link.setAttribute("aria-expanded", "false");
    link.focus();
  };
  link.addEventListener("click", () => {
    share.hidden = false;
    link.setAttribute("aria-expanded", "true");
    copyUrl(url);
  });
  fmt.addEventListener("change", sync);
  share.querySelector(".copy").addEventListener("click", () => copyUrl(url));
  share.querySelector(".close").addEventListener("click", closeShare);
  share.addEventListener("keydown", (e) => e.key === "Escape" && (e.preventDefault(), closeShare()));

  if (editable) li.querySelector(".row").append(deleteButton(item, onDeleteArmed, onDelete));
  return li;
}

/** Copy a URL field's value; without a clipboard, select the field for Ctrl+C. */
async function copyUrl(field, what = null) {
  const ext = field.value.slice(field.value.lastIndexOf(".") + 1);
  try {
    if (!navigator.clipboard?.writeText) throw new Error("no clipboard");
    await navigator.clipboard.writeText(field.value);
    toast(what ? `Copied the ${what}` : `Copied the texture URL (.${ext})`);
  } catch {
    field.focus();
    field.select();
    toast("Clipboard unavailable: the URL is selected, press Ctrl+C to copy it");
  }
}

/** Delete in two presses: the first turns the button into "Delete?" for a few seconds (Esc,
 * leaving it or waiting puts it back), the second deletes. */
function deleteButton(item, onArmed, onDelete) {
  const btn = document.createElement("button");
  btn.type = "button";
  btn.className = "act del";
  const idle = () => {
    clearTimeout(timer);
    timer = null;
    btn.classList.remove("confirm");
    btn.innerHTML = ICON_TRASH;
    btn.title = "Delete from the library";
    btn.setAttribute("aria-label", `Delete ${item.name}`);
  };
  let timer = null;
  idle();
  btn.addEventListener("click", () => {
    if (!timer) {
      btn.classList.add("confirm");
      btn.textContent = "Delete?";
      btn.title = "Press again to delete";
      btn.setAttribute("aria-label", `Confirm: delete ${item.name}`);
      onArmed();
      timer = setTimeout(idle, CONFIRM_MS);
      return;
    }
    idle();
    onDelete(item, btn);
  });
  btn.addEventListener("blur", () => timer && idle());
  btn.addEventListener("keydown", (e) => e.key === "Escape" && timer && (e.preventDefault(), idle()));
  return btn;
}
