// <color-picker>: saturation/value area, hue and alpha sliders and a hex field.
//
// Set ``value`` ("#rrggbb" or "#rrggbbaa"). It dispatches ``color-change`` {hex, phase} with
// phase "start" | "move" | "end" while a slider is dragged and "commit" for a keyboard step or
// a valid hex entry. An invalid hex entry dispatches nothing: the field says what is wrong
// (aria-invalid + a message) until it is fixed or Escape restores the current colour.
// Where the browser has the EyeDropper API a button beside the swatch picks a colour from the
// screen ("commit"; the alpha stays, a screen pixel has none); elsewhere the button is hidden.

import { formatHex, hsvToRgb, parseHex, rgbToHsv } from "../color.js";
import { pointerDrag } from "../pointer-drag.js";
import { Component, html } from "./base.js";

const template = html(`
<style>
  :host { display: grid; grid-template-columns: 1fr; gap: 8px; user-select: none;
          -webkit-user-select: none; --r: 6px; }
  .sv { position: relative; height: 120px; border-radius: var(--r); cursor: crosshair;
        background: linear-gradient(to top, #000, rgba(0,0,0,0)),
                    linear-gradient(to right, #fff, hsl(var(--hue, 0) 100% 50%));
        touch-action: none; outline: none; }
  .bar { position: relative; height: 12px; border-radius: 6px; cursor: ew-resize;
         touch-action: none; outline: none; }
  .hue { background: linear-gradient(to right, #f00 0%, #ff0 17%, #0f0 33%, #0ff 50%, #00f 67%,
                                      #f0f 83%, #f00 100%); }
  .alpha { background:
      linear-gradient(to right, rgba(var(--rgb), 0), rgba(var(--rgb), 1)),
      repeating-conic-gradient(#8a8d92 0 25%, #5c5f64 0 50%) 0 0 / 8px 8px; }
  .knob { position: absolute; width: 14px; height: 14px; margin: -7px 0 0 -7px;
          border-radius: 50%; border: 2px solid #fff; box-sizing: border-box;
          box-shadow: 0 0 0 1px rgba(0,0,0,.5), 0 1px 3px rgba(0,0,0,.6);
          background: var(--c); pointer-events: none; }
  .bar .knob { top: 50%; }
  .sv:focus-visible .knob, .bar:focus-visible .knob {
          box-shadow: 0 0 0 1px rgba(0,0,0,.5), 0 0 0 4px var(--focus, rgba(232,180,90,.5)); }
  .row { display: flex; gap: 8px; align-items: center; }
  .swatch { width: 28px; height: 28px; border-radius: 4px; flex: none;
            background: linear-gradient(var(--c), var(--c)),
              repeating-conic-gradient(#8a8d92 0 25%, #5c5f64 0 50%) 0 0 / 8px 8px;
            box-shadow: inset 0 0 0 1px rgba(255,255,255,.15); }
  input { flex: 1; min-width: 0; font: 13px/1.2 var(--mono, ui-monospace, monospace);
          color: var(--fg, #e6e7e9); background: var(--field, #17191c);
          border: 1px solid var(--line, #3a3e44); border-radius: 4px; padding: 6px 8px; }
  input:focus { outline: none; border-color: var(--accent, #e8b45a); }
  .dropper { flex: none; width: 28px; height: 28px; padding: 0; display: grid; place-items: center;
             color: var(--fg, #e6e7e9); background: var(--field, #17191c); cursor: pointer;
             border: 1px solid var(--line, #3a3e44); border-radius: 4px; }
  .dropper:hover, .dropper:focus-visible { border-color: var(--accent, #e8b45a); outline: none; }
  .dropper[hidden] { display: none; }
  input[aria-invalid="true"] { border-color: var(--danger, #e5645a); }
  .error { min-height: 1.2em; margin: -4px 0 0; font-size: 12px; color: var(--danger, #e5645a); }
</style>
<div class="sv" part="sv" role="slider" tabindex="0" aria-label="Saturation and brightness"
     aria-valuemin="0" aria-valuemax="100"><div class="knob"></div></div>
<div class="bar hue" part="hue" role="slider" tabindex="0" aria-label="Hue" aria-valuemin="0"
     aria-valuemax="360"><div class="knob"></div></div>
<div class="bar alpha" part="alpha" role="slider" tabindex="0" aria-label="Alpha"
     aria-valuemin="0" aria-valuemax="100"><div class="knob"></div></div>
<div class="row">
  <span class="swatch" part="swatch"></span>
  <button class="dropper" part="dropper" type="button" hidden title="Pick a colour from the screen"
          aria-label="Pick a colour from the screen"><svg width="16" height="16" viewBox="0 0 16 16"
          aria-hidden="true" fill="none" stroke="currentColor" stroke-width="1.5"
          stroke-linejoin="round"><path d="M10.5 2.5l3 3-2 2-3-3zM9 6l-6 6v1.5h1.5l6-6"/></svg></button>
  <input class="hex" part="hex" spellcheck="false" autocomplete="off" maxlength="9"
         aria-label="Hex colour" aria-describedby="err">
</div>
<p class="error" id="err" role="alert" aria-live="polite"></p>`);

export class ColorPicker extends Component {
  #hsva = { h: 0, s: 0, v: 0, a: 1 };
  #hex = "#000000";
  #dragging = false;

  constructor() {
    super(template);
    this.sv = this.$(".sv");
    this.hue = this.$(".hue");
    this.alpha = this.$(".alpha");
    this.input = this.$("input");
    this.errorEl = this.$(".error");
    this.dropper = this.$(".dropper");
    this.dropper.hidden = typeof window.EyeDropper !== "function";
    this.dropper.addEventListener("click", () => this.#pickFromScreen());

    for (const [el, kind] of [[this.sv, "sv"], [this.hue, "h"], [this.alpha, "a"]]) {
      pointerDrag(el, {
        start: (e) => {
          el.focus();
          this.#dragging = true;
          this.#changed("start");
          this.#apply(kind, el, e);
          this.#changed("move");
          return kind;
        },
        move: (e) => {
          this.#apply(kind, el, e);
          this.#changed("move");
        },
        end: () => {
          this.#dragging = false;
          this.#changed("end");
        },
      });
      el.addEventListener("keydown", (e) => this.#key(e, kind));
    }
    this.input.addEventListener("input", () => this.#typed(false));
    this.input.addEventListener("change", () => this.#typed(true));
    this.input.addEventListener("keydown", (e) => {
      if (e.key === "Enter") this.#typed(true);
      if (e.key === "Escape") {
        this.#showError("");
        this.#sync(true);
      }
    });
    this.input.addEventListener("blur", () => {
      if (!this.error) this.#sync(true);
    });
  }

  get value() {
    return this.#hex;
  }

  set value(hex) {
    const c = parseHex(hex);
    if (!c) return;
    const canonical = formatHex(c);
    if (canonical === this.#hex && this.#dragging) return;
    if (canonical !== formatHex(this.#rgba())) {
      const hsv = rgbToHsv(c);
      // Grey and black have no hue: keep the slider where the artist left it.
      this.#hsva = { h: hsv.s > 0 && hsv.v > 0 ? hsv.h : this.#hsva.h,
                     s: hsv.v > 0 ? hsv.s : this.#hsva.s, v: hsv.v, a: c.a };
    }
    this.#hex = canonical;
    const typing = this.shadowRoot.activeElement === this.input;
    this.#sync(!typing);
    if (!typing) this.#showError("");
  }

  /** The hex field's current error message ("" when valid). */
  get error() {
    return this.errorEl.textContent;
  }

  #rgba() {
    const { r, g, b } = hsvToRgb(this.#hsva);
    return { r, g, b, a: this.#hsva.a };
  }

  #sync(writeField) {
    const { h, s, v, a } = this.#hsva;
    const rgb = hsvToRgb(this.#hsva);
    const opaque = formatHex({ ...rgb, a: 1 });
    this.style.setProperty("--hue", String(h));
    this.style.setProperty("--c", this.#hex);
    this.style.setProperty("--rgb", [rgb.r, rgb.g, rgb.b].map((x) => Math.round(x * 255)).join(","));
    this.sv.firstElementChild.style.cssText = `left:${s * 100}%;top:${(1 - v) * 100}%;--c:${opaque}`;
    this.hue.firstElementChild.style.cssText = `left:${(h / 360) * 100}%;--c:hsl(${h} 100% 50%)`;
    this.alpha.firstElementChild.style.cssText = `left:${a * 100}%;--c:${this.#hex}`;
    this.sv.setAttribute("aria-valuenow", String(Math.round(v * 100)));
    this.sv.setAttribute("aria-valuetext", `saturation ${Math.round(s * 100)}%, brightness ${Math.round(v * 100)}%`);
    this.hue.setAttribute("aria-valuenow", String(Math.round(h)));
    this.alpha.setAttribute("aria-valuenow", String(Math.round(a * 100)));
    if (writeField) this.input.value = this.#hex;
  }

  #showError(message) {
    this.errorEl.textContent = message;
    this.input.setAttribute("aria-invalid", message ? "true" : "false");
  }

  #typed(commit) {
    const text = this.input.value.trim();
    const c = parseHex(text);
    if (!c) {
      // While typing, an incomplete value is only an error once it can't become valid.
      const partial = /^#?[0-9a-f]{0,8}$/i.test(text) && !commit;
      this.#showError(partial ? "" : "Use #rrggbb or #rrggbbaa (hex digits 0-9, a-f)");
      return;
    }
    if (!commit && !/^#?([0-9a-f]{6}|[0-9a-f]{8})$/i.test(text)) {
      this.#showError("");
      return; // "#ff" is a prefix of "#ff8800", not yet the colour "#ffff"
    }
    this.#showError("");
    this.value = formatHex(c);
    this.#changed("commit");
  }

  async #pickFromScreen() {
    let picked;
    try {
      picked = await new window.EyeDropper().open();
    } catch (err) {
      // Escape (or a click away) cancels the pick: nothing to say.
      if (err?.name !== "AbortError") this.#showError("The eyedropper could not read the screen");
      return;
    }
    const c = parseHex(picked?.sRGBHex ?? "");
    if (!c) return this.#showError("The eyedropper gave no colour");
    this.#showError("");
    this.value = formatHex({ ...c, a: this.#hsva.a });
    this.#changed("commit");
  }

  #changed(phase) {
    this.emit("color-change", { hex: this.#hex, phase });
  }

  #apply(kind, el, e) {
    const r = el.getBoundingClientRect();
    const x = Math.min(1, Math.max(0, (e.clientX - r.left) / r.width));
    const y = Math.min(1, Math.max(0, (e.clientY - r.top) / r.height));
    if (kind === "sv") Object.assign(this.#hsva, { s: x, v: 1 - y });
    else if (kind === "h") this.#hsva.h = x * 359.999;
    else this.#hsva.a = x;
    this.#hex = formatHex(this.#rgba());
    this.#sync(true);
    this.#showError("");
  }

  #key(e, kind) {
    const big = e.shiftKey ? 10 : 1;
    const d = { ArrowRight: 1, ArrowUp: 1, ArrowLeft: -1, ArrowDown: -1 }[e.key];
    if (d === undefined) return;
    e.preventDefault();
    const c = this.#hsva;
    const clamp01 = (x) => Math.min(1, Math.max(0, x));
    if (kind === "h") c.h = Math.min(359.999, Math.max(0, c.h + d * big));
    else if (kind === "a") c.a = clamp01(c.a + (d * big) / 100);
    else if (e.key === "ArrowLeft" || e.key === "ArrowRight") c.s = clamp01(c.s + (d * big) / 100);
    else c.v = clamp01(c.v + (d * big) / 100);
    this.#hex = formatHex(this.#rgba());
    this.#sync(true);
    this.#changed("commit");
  }
}

customElements.define("color-picker", ColorPicker);
