// <texel-strip>: the sampled shade table, one canvas pixel per texel, scaled up with
// nearest-neighbour filtering so the artist sees exactly the texels the renderer looks up.
//
// Set ``texels`` to the /api/ramps/sample list ([[r, g, b, a], ...] floats in [0, 1]). The
// element mirrors them in ``data-texels`` (space-separated "#rrggbbaa") for scripts and tests,
// and shows the texel under the pointer (index, u range, hex, floats).

import { formatHex } from "../color.js";
import { Component, html } from "./base.js";

const template = html(`
<style>
  :host { display: block; position: relative; }
  .wrap { position: relative; height: var(--strip-height, 28px); border-radius: 3px; overflow: hidden;
          background: repeating-conic-gradient(#3a3d42 0 25%, #2b2e33 0 50%) 0 0 / 10px 10px;
          box-shadow: inset 0 0 0 1px rgba(255,255,255,.08); }
  canvas { position: absolute; inset: 0; width: 100%; height: 100%; display: block;
           image-rendering: pixelated; image-rendering: crisp-edges; }
  .cursor { position: absolute; top: 0; bottom: 0; pointer-events: none; display: none;
            box-shadow: inset 0 0 0 1px rgba(255,255,255,.85), 0 0 0 1px rgba(0,0,0,.6); }
  .readout { margin-top: 4px; height: 16px; font: 11px/16px var(--mono, ui-monospace, monospace);
             color: var(--muted, #8b9099); white-space: nowrap; overflow: hidden;
             text-overflow: ellipsis; }
</style>
<div class="wrap"><canvas width="1" height="1"></canvas><div class="cursor"></div></div>
<div class="readout" aria-live="off"></div>`);

export class TexelStrip extends Component {
  #texels = [];
  #hover = -1;

  constructor() {
    super(template);
    this.canvas = this.$("canvas");
    this.cursor = this.$(".cursor");
    this.readout = this.$(".readout");
    const wrap = this.$(".wrap");
    wrap.addEventListener("pointermove", (e) => {
      const r = wrap.getBoundingClientRect();
      const n = this.#texels.length;
      this.#hover = n ? Math.min(n - 1, Math.max(0, Math.floor(((e.clientX - r.left) / r.width) * n))) : -1;
      this.#describe();
    });
    wrap.addEventListener("pointerleave", () => {
      this.#hover = -1;
      this.#describe();
    });
  }

  connectedCallback() {
    this.setAttribute("role", "img");
    this.#describe();
  }

  get texels() {
    return this.#texels;
  }

  set texels(list) {
    this.#texels = Array.isArray(list) ? list : [];
    const n = this.#texels.length;
    const ctx = this.canvas.getContext("2d");
    this.canvas.width = Math.max(1, n);
    this.canvas.height = 1;
    const img = ctx.createImageData(Math.max(1, n), 1);
    this.#texels.forEach((t, i) => {
      for (let k = 0; k < 4; k++) img.data[i * 4 + k] = Math.round(Math.min(1, Math.max(0, t[k] ?? 1)) * 255);
    });
    ctx.putImageData(img, 0, 0);
    const hexes = this.#texels.map(([r, g, b, a = 1]) => formatHex({ r, g, b, a }, true));
    this.dataset.texels = hexes.join(" ");
    this.dataset.width = String(n);
    this.setAttribute("aria-label", `Shade table, ${n} texels`);
    if (this.#hover >= n) this.#hover = -1;
    this.#describe();
  }

  #describe() {
    const n = this.#texels.length;
    const i = this.#hover;
    if (i < 0 || !n) {
      this.cursor.style.display = "none";
      this.readout.textContent = n ? `${n} texels · nearest · texel i samples u = (i + ½) / ${n}` : "";
      return;
    }
    const [r, g, b, a = 1] = this.#texels[i];
    this.cursor.style.cssText = `display:block;left:${(i / n) * 100}%;width:${100 / n}%`;
    const f = (x) => x.toFixed(3);
    const alpha = a < 1 ? ` ${f(a)}` : "";
    this.readout.textContent =
      `texel ${i} · u ${f(i / n)}–${f((i + 1) / n)} · ${formatHex({ r, g, b, a })} · ` +
      `${f(r)} ${f(g)} ${f(b)}${alpha}`;
  }
}

customElements.define("texel-strip", TexelStrip);
