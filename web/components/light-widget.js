// <light-widget>: a small lit sphere with a handle where the light comes from; drag the handle
// (or press the arrow keys) to aim the light.
//
// ``value`` is {azimuth, elevation, space} in degrees, the render request's convention: the
// sphere is seen from +z (the viewer in view space, the front of the mesh in world space),
// azimuth 0 faces it, positive azimuth is to the right, elevation up. A handle on the far side
// (|azimuth| > 90) is drawn hollow. Dispatches ``light-aim`` {azimuth, elevation, phase} with
// phase "start" | "move" | "end" | "key"; a drag keeps the hemisphere it started on.

import { pointerDrag } from "../pointer-drag.js";
import { Component, html } from "./base.js";

const R = 40; // the sphere's radius in the SVG's units

const template = html(`
<style>
  :host { display: inline-grid; justify-items: center; gap: 2px; user-select: none;
          -webkit-user-select: none; touch-action: none; outline: none; }
  svg { width: var(--size, 76px); height: var(--size, 76px); cursor: crosshair; overflow: visible; }
  :host(:focus-visible) svg { filter: drop-shadow(0 0 2px var(--accent, #e8b45a)); }
  .rim { fill: none; stroke: rgba(255,255,255,.28); stroke-width: 1; }
  .ray { stroke: var(--accent, #e8b45a); stroke-width: 1.2; stroke-dasharray: 2 2; }
  .knob { fill: var(--accent, #e8b45a); stroke: #111; stroke-width: 1.2; }
  .knob.behind { fill: #1b1d20; stroke: var(--accent, #e8b45a); stroke-width: 1.6; }
  .caption { font: 10px/1.2 var(--sans, system-ui, sans-serif); color: rgba(255,255,255,.55);
             text-align: center; white-space: nowrap; pointer-events: none; }
</style>
<svg viewBox="-50 -50 100 100" role="presentation">
  <defs><radialGradient id="shade" cx="0.5" cy="0.5" r="0.75" fx="0.5" fy="0.5">
    <stop offset="0" stop-color="#eceae4"/><stop offset="0.55" stop-color="#8d8f96"/>
    <stop offset="1" stop-color="#2c2e33"/></radialGradient></defs>
  <circle class="ball" r="${R}" fill="url(#shade)"/>
  <circle class="rim" r="${R}"/>
  <line class="ray" x1="0" y1="0" x2="0" y2="0"/>
  <circle class="knob" r="6"/>
</svg>
<div class="caption" part="caption"></div>`);

const rad = (d) => (d * Math.PI) / 180;
const deg = (r) => (r * 180) / Math.PI;

/** {azimuth, elevation} -> the unit direction towards the light (+z faces the viewer). */
export function direction(azimuth, elevation) {
  const a = rad(azimuth);
  const e = rad(elevation);
  return [Math.cos(e) * Math.sin(a), Math.sin(e), Math.cos(e) * Math.cos(a)];
}

/** A point on the disc (x right, y up, radius 1; outside is pulled onto the rim) on the front
 * (``front``) or back hemisphere -> whole-degree {azimuth, elevation}. */
export function aim(x, y, front = true) {
  const len = Math.hypot(x, y);
  if (len > 1) {
    x /= len;
    y /= len;
  }
  const z = Math.sqrt(Math.max(0, 1 - x * x - y * y)) * (front ? 1 : -1);
  return { azimuth: Math.round(deg(Math.atan2(x, z))), elevation: Math.round(deg(Math.asin(Math.max(-1, Math.min(1, y))))) };
}

export class LightWidget extends Component {
  #value = { azimuth: 0, elevation: 0, space: "view" };

  constructor() {
    super(template);
    this.svg = this.$("svg");
    this.knob = this.$(".knob");
    this.ray = this.$(".ray");
    this.caption = this.$(".caption");
    this.gradient = this.$("#shade");
    pointerDrag(this.svg, {
      start: (e) => {
        this.focus({ preventScroll: true });
        const front = Math.abs(this.#value.azimuth) <= 90;
        this.#aimAt(e, front, "start");
        return { front };
      },
      move: (e, d) => this.#aimAt(e, d.front, "move"),
      end: () => this.emit("light-aim", { ...this.#angles(), phase: "end" }),
    });
    this.addEventListener("keydown", (e) => this.#key(e));
  }

  connectedCallback() {
    this.tabIndex = 0;
    this.setAttribute("role", "group");
    this.#draw();
  }

  get value() {
    return { ...this.#value };
  }

  set value(v) {
    this.#value = { ...this.#value, ...v };
    this.#draw();
  }

  #angles() {
    return { azimuth: this.#value.azimuth, elevation: this.#value.elevation };
  }

  #aimAt(e, front, phase) {
    const box = this.svg.getBoundingClientRect();
    const scale = (box.width / 100) * R; // client pixels per unit of the disc
    const x = (e.clientX - (box.left + box.width / 2)) / scale;
    const y = -(e.clientY - (box.top + box.height / 2)) / scale;
    this.#value = { ...this.#value, ...aim(x, y, front) };
    this.#draw();
    this.emit("light-aim", { ...this.#angles(), phase });
  }

  #key(e) {
    const step = e.shiftKey ? 15 : 5;
    const v = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] }[e.key];
    if (!v || e.ctrlKey || e.metaKey || e.altKey) return;
    e.preventDefault();
    const { azimuth, elevation } = this.#value;
    this.#value.azimuth = azimuth + v[0];
    this.#value.elevation = Math.max(-90, Math.min(90, elevation + v[1]));
    this.#draw();
    this.emit("light-aim", { ...this.#angles(), phase: "key" });
  }

  #draw() {
    const { azimuth, elevation, space } = this.#value;
    const [x, y, z] = direction(azimuth, elevation);
    const px = x * R;
    const py = -y * R;
    this.knob.setAttribute("cx", px.toFixed(2));
    this.knob.setAttribute("cy", py.toFixed(2));
    this.knob.classList.toggle("behind", z < 0);
    this.ray.setAttribute("x2", px.toFixed(2));
    this.ray.setAttribute("y2", py.toFixed(2));
    // The bright spot sits where the light meets the sphere; from behind, the ball goes dark.
    const f = (t) => String(0.5 + 0.42 * t);
    this.gradient.setAttribute("fx", f(x));
    this.gradient.setAttribute("fy", f(-y));
    this.gradient.setAttribute("cx", f(x * 0.6));
    this.gradient.setAttribute("cy", f(-y * 0.6));
    this.$(".ball").style.opacity = z < 0 ? "0.45" : "1";
    const where = space === "world" ? "world: stays with the mesh" : "view: turns with the camera";
    this.caption.textContent = `drag to aim the light · ${space}`;
    this.title = `Light ${Math.round(azimuth)}° azimuth, ${Math.round(elevation)}° elevation (${where}). ` +
      "Drag the dot or use the arrow keys.";
    this.setAttribute("aria-label", this.title);
  }
}

customElements.define("light-widget", LightWidget);
