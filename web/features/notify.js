// Toasts and field errors, separate so every feature reports errors the same way and in the same places.

import { $ } from "./dom.js";

const el = {
  toast: $("#toast"),
  stopsError: $("#stops-error"),
  widthError: $("#width-error"),
  meshError: $("#mesh-error"),
  outlineError: $("#outline-error"),
};

let toastTimer = null;
export function toast(message, { error = false, ms = 3200 } = {}) {
  el.toast.textContent = message;
  el.toast.classList.toggle("error", error);
  el.toast.classList.add("on");
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => el.toast.classList.remove("on"), ms);
}

/** Put an API error's message next to the field it names; returns whether it found one. */
export function showFieldError(err) {
  const field = err?.field || "";
  const target =
    /^(stops|ramp\.stops)/.test(field) ? el.stopsError
    : /(^|\.)width$/.test(field) && !/outline/.test(field) ? el.widthError
    : /^mesh/.test(field) ? el.meshError
    : /^outline/.test(field) ? el.outlineError
    : null;
  if (!target) return false;
  target.textContent = err.message;
  return true;
}

export function clearFieldErrors(...targets) {
  for (const t of targets) t.textContent = "";
}
