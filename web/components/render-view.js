// <render-view>: the server-rendered preview. Drag to orbit the camera, Shift-drag (or the
// right button) to move the light, wheel to zoom; arrow keys orbit when it has focus.
//
// Dispatches ``orbit`` {dyaw, dpitch, phase}, ``light-drag`` {dazimuth, delevation, phase} and
// ``zoom`` {factor}, in degrees; phase is "start" | "move" | "end" | "key".
// ``show(src, {seq, timings})`` swaps the image; ``busy`` and ``error`` reflect the request.

import { pointerDrag } from "../pointer-drag.js";
import { Component, html } from "./base.js";

const template = html(`
<style>
  :host { display: block; position: relative; overflow: hidden; outline: none;
          background: var(--preview-bg, #111214); border-radius: 6px; cursor: grab;
          touch-action: none; user-select: none; -webkit-user-select: none; }
  :host(:focus-visible) { box-shadow: 0 0 0 2px var(--focus, rgba(232,180,90,.6)); }
  :host(.dragging) { cursor: grabbing; }
  :host(.lighting) { cursor: crosshair; }
  img { position: absolute; inset: 0; margin: auto; max-width: 100%; max-height: 100%;
        width: 100%; height: 100%; object-fit: contain; display: block; pointer-events: none;
        -webkit-user-drag: none; }
  img:not([src]) { display: none; }
  .bar { position: absolute; left: 0; right: 0; top: 0; height: 2px; overflow: hidden;
         opacity: 0; transition: opacity .15s; }
  :host([busy]) .bar { opacity: 1; transition-delay: .15s; }
  .bar::after { content: ""; position: absolute; top: 0; bottom: 0; width: 30%;
                background: var(--accent, #e8b45a); animation: slide 1s ease-in-out infinite; }
  @keyframes slide { from { left: -30%; } to { left: 100%; } }
  .msg { position: absolute; left: 12px; right: 12px; bottom: 12px; padding: 8px 10px;
         border-radius: 4px; background: rgba(40, 18, 16, .92); color: #f4b0a8;
         font-size: 12px; display: none; }
  :host([error]) .msg { display: block; }
  .hint { position: absolute; left: 10px; top: 8px; font-size: 11px; color: rgba(255,255,255,.38);
          pointer-events: none; }
  .timings { position: absolute; right: 10px; bottom: 8px; pointer-events: none;
             font: 11px/1.3 var(--mono, ui-monospace, monospace); color: rgba(255,255,255,.45);
             text-align: right; white-space: pre; }
</style>
<img alt="Cel-shaded preview" draggable="false">
<div class="bar"></div>
<div class="hint">drag: orbit · right- or shift-drag: light · wheel: zoom</div>
<div class="timings" part="timings"></div>
<div class="msg" role="alert"></div>`);

const DEG_PER_PX = 0.45;

export class RenderView extends Component {
  constructor() {
    super(template);
    this.img = this.$("img");
    this.timingsEl = this.$(".timings");
    this.msg = this.$(".msg");
    // The primary button orbits, Shift or the right button moves the light.
    pointerDrag(this, {
      buttons: [0, 2],
      start: (e) => this.#down(e),
      move: (e, d) => this.#move(e, d),
      end: (e, d) => this.#up(d),
    });
    this.addEventListener("contextmenu", (e) => e.preventDefault());
    this.addEventListener("wheel", (e) => {
      e.preventDefault();
      this.emit("zoom", { factor: Math.exp(-e.deltaY * 0.0015) });
    }, { passive: false });
    this.addEventListener("keydown", (e) => this.#key(e));
  }

  connectedCallback() {
    this.tabIndex = 0;
    this.setAttribute("role", "img");
    this.setAttribute("aria-label", "Preview. Drag or arrow keys: orbit. Shift: move the light.");
  }

  /** The image's element (tests read its pixels). */
  get image() {
    return this.img;
  }

  show(src, { seq = null, timings = null } = {}) {
    this.img.src = src;
    if (seq !== null) this.dataset.seq = String(seq);
    this.timings = timings;
    // Once decoded the size is known; only if no newer image replaced this one meanwhile.
    this.img.decode().then(() => this.img.src === src && (this.timings = timings), () => {});
    this.error = "";
  }

  /** Server timings ({name_ms: number}): the render and the whole request are shown; every
   * entry is kept in ``data-timings`` for anyone who wants the breakdown. */
  set timings(t) {
    if (!t || typeof t !== "object") {
      this.timingsEl.textContent = "";
      delete this.dataset.timings;
      return;
    }
    this.dataset.timings = JSON.stringify(t);
    const ms = (v) => (v < 10 ? v.toFixed(1) : String(Math.round(v)));
    const parts = [];
    if (typeof t.total_ms === "number") parts.push(`render ${ms(t.total_ms)}`);
    if (typeof t.request_ms === "number") parts.push(`request ${ms(t.request_ms)}`);
    if (!parts.length) {
      for (const [k, v] of Object.entries(t)) if (typeof v === "number") parts.push(`${k.replace(/_ms$/, "")} ${ms(v)}`);
    }
    const size = this.img.naturalWidth ? `${this.img.naturalWidth}×${this.img.naturalHeight} · ` : "";
    this.timingsEl.textContent = parts.length ? `${size}${parts.slice(0, 3).join(" · ")} ms` : "";
  }

  set busy(on) {
    this.toggleAttribute("busy", !!on);
  }

  set error(message) {
    this.msg.textContent = message || "";
    this.toggleAttribute("error", !!message);
  }

  #down(e) {
    this.focus({ preventScroll: true });
    const light = e.shiftKey || e.button === 2;
    this.classList.add(light ? "lighting" : "dragging");
    this.emit(light ? "light-drag" : "orbit", light
      ? { dazimuth: 0, delevation: 0, phase: "start" } : { dyaw: 0, dpitch: 0, phase: "start" });
    return { x: e.clientX, y: e.clientY, light };
  }

  #move(e, d) {
    const dx = (e.clientX - d.x) * DEG_PER_PX;
    const dy = (e.clientY - d.y) * DEG_PER_PX;
    d.x = e.clientX;
    d.y = e.clientY;
    if (d.light) this.emit("light-drag", { dazimuth: dx, delevation: -dy, phase: "move" });
    else this.emit("orbit", { dyaw: -dx, dpitch: dy, phase: "move" });
  }

  #up(d) {
    this.classList.remove("dragging", "lighting");
    this.emit(d.light ? "light-drag" : "orbit", d.light
      ? { dazimuth: 0, delevation: 0, phase: "end" } : { dyaw: 0, dpitch: 0, phase: "end" });
  }

  #key(e) {
    const step = e.altKey ? 1 : 5;
    const v = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] }[e.key];
    if (!v || e.ctrlKey || e.metaKey) return;
    e.preventDefault();
    if (e.shiftKey) this.emit("light-drag", { dazimuth: v[0], delevation: v[1], phase: "key" });
    else this.emit("orbit", { dyaw: -v[0], dpitch: -v[1], phase: "key" });
  }
}

customElements.define("render-view", RenderView);
