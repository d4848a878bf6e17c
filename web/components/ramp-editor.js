// <ramp-editor>: the gradient bar with draggable stops.
//
// It is controlled: set ``ramp`` (the editor's ramp, see ramp-math.js) and ``selected`` (a stop
// id); it never changes them itself but dispatches intents, which bubble out of the shadow root:
//   stop-select {id}                 a stop was pressed, or [ ] / Alt+arrows moved the selection
//   stop-add    {position, color}    the bar was clicked where no stop is, or + / Insert
//   stop-move   {id, position, phase: "start" | "move" | "end"}
//   stop-remove {id}                 Delete / Backspace on the focused stop
//   stop-fields {id}                 Enter: go to the selected stop's colour field
// The stops are one Tab stop (roving focus: only the selected handle is tabbable). On it,
// arrows move the stop by one texel (Shift: ten), Home/End to the ends; a key held down (or
// pressed once) is one gesture, "start" on the first press, "end" on release or blur, so the
// app makes it one undo step. Each handle's text names the texel where its band starts.
// With ``snap`` on, a dragged stop lands on a texel edge k/W, where its band then starts;
// holding Shift during a drag inverts ``snap`` for as long as it is held (Shift, because Ctrl
// is undo/redo/save and a Ctrl+click is the context menu on macOS).

import { formatHex } from "../color.js";
import { pointerDrag } from "../pointer-drag.js";
import { evaluate, midpointBeside, positionForKey, snapToEdge, sortStops, stopBands } from "../ramp-math.js";
import { Component, html } from "./base.js";

const template = html(`
<style>
  :host { display: block; user-select: none; -webkit-user-select: none; touch-action: none;
          --stop-size: 14px; }
  .frame { position: relative; padding: 0 calc(var(--stop-size) / 2 + 1px); }
  .track { position: relative; height: 48px; border-radius: 4px; overflow: hidden;
           cursor: copy; box-shadow: inset 0 0 0 1px rgba(255,255,255,.08);
           background: repeating-conic-gradient(#3a3d42 0 25%, #2b2e33 0 50%) 0 0 / 12px 12px; }
  canvas { position: absolute; inset: 0; width: 100%; height: 100%; display: block; }
  .ticks { position: absolute; left: 0; right: 0; top: auto; bottom: 0; height: 6px; pointer-events: none;
           opacity: .55; }
  .lane { position: relative; height: 30px; cursor: copy; }
  .stop { position: absolute; top: 2px; width: var(--stop-size); height: 24px;
          margin-left: calc(var(--stop-size) / -2); cursor: grab; outline: none;
          box-sizing: border-box; }
  .stop::before { content: ""; position: absolute; left: 50%; top: -1px; width: 0; height: 0;
                  margin-left: -5px; border: 5px solid transparent; border-top: 0;
                  border-bottom: 6px solid var(--ring, #8b9099); }
  .stop .chip { position: absolute; left: 0; right: 0; top: 6px; bottom: 0; border-radius: 3px;
                background: var(--c); box-shadow: 0 0 0 1.5px var(--ring, #8b9099),
                0 1px 3px rgba(0,0,0,.5); }
  .stop[aria-selected="true"] { --ring: var(--accent, #e8b45a); z-index: 2; }
  .stop:focus-visible .chip { box-shadow: 0 0 0 1.5px var(--ring, #8b9099),
                              0 0 0 4px var(--focus, rgba(232,180,90,.45)); }
  .stop.dragging { cursor: grabbing; }
  /* A stop no texel centre reaches at this width: hollow, dashed, still draggable. */
  .stop.unreached .chip { background: repeating-linear-gradient(135deg, var(--c) 0 3px,
                          transparent 3px 6px); box-shadow: 0 0 0 1.5px var(--danger, #e5645a); }
  .stop.unreached::before { border-bottom-color: var(--danger, #e5645a); }
</style>
<div class="frame">
  <div class="track" part="track"><canvas></canvas><canvas class="ticks"></canvas></div>
  <div class="lane" part="lane"></div>
</div>`);

export class RampEditor extends Component {
  #ramp = null;
  #selected = null;
  #handles = new Map(); // id -> element; reused across renders so focus survives a re-sort
  #drag = null;
  #key = null; // the key held on a handle: {id, key}, one gesture until it is released
  #resize = null;
  #trackWidth = 0; // CSS pixels, from the ResizeObserver: read per paint, it forced a layout
  #ticksFor = ""; // the track width and table width the tick canvas was last drawn for
  /** Snap dragged stops to texel edges (Shift inverts it during a drag). */
  snap = false;

  constructor() {
    super(template);
    this.track = this.$(".track");
    this.canvas = this.$("canvas");
    this.ticks = this.$(".ticks");
    this.lane = this.$(".lane");
    this.track.addEventListener("click", (e) => this.#addAt(e));
    this.lane.addEventListener("click", (e) => e.target === this.lane && this.#addAt(e));
  }

  connectedCallback() {
    if (!this.hasAttribute("role")) this.setAttribute("role", "group");
    if (!this.hasAttribute("aria-label")) this.setAttribute("aria-label", "Ramp stops");
    this.#resize = new ResizeObserver(([entry]) => {
      this.#trackWidth = entry.contentRect.width;
      this.#paint();
    });
    this.#resize.observe(this.track);
  }

  disconnectedCallback() {
    this.#resize?.disconnect();
  }

  get ramp() {
    return this.#ramp;
  }

  set ramp(ramp) {
    this.#ramp = ramp;
    this.#render();
  }

  get selected() {
    return this.#selected;
  }

  set selected(id) {
    this.#selected = id;
    this.#render();
  }

  /** Focus the handle of a stop (after a keyboard add or a delete). */
  focusStop(id) {
    this.#handles.get(id)?.focus();
  }

  /** ``rect``: the track's box, measured once a drag (it does not move during one): measuring
   * it on every move forced a style and layout pass after the last move's changes. */
  #positionAt(clientX, r = this.track.getBoundingClientRect()) {
    return r.width > 0 ? (clientX - r.left) / r.width : 0;
  }

  #addAt(e) {
    if (!this.#ramp || this.#drag?.moved) return;
    const position = Math.min(1, Math.max(0, this.#positionAt(e.clientX)));
    const [r, g, b, a] = evaluate(this.#ramp, position);
    this.emit("stop-add", { position, color: formatHex({ r, g, b, a }) });
  }

  #handleFor(stop) {
    let el = this.#handles.get(stop.id);
    if (el) return el;
    el = document.createElement("div");
    el.className = "stop";
    el.tabIndex = -1;
    el.dataset.id = stop.id;
    el.setAttribute("role", "slider");
    el.setAttribute("aria-valuemin", "0");
    el.setAttribute("aria-valuemax", "1");
    el.setAttribute("aria-orientation", "horizontal");
    el.innerHTML = `<span class="chip"></span>`;
    pointerDrag(el, {
      start: (e) => this.#dragStart(e, el),
      move: (e, d) => this.#dragMove(e, d),
      end: (e, d) => this.#dragEnd(el, d),
    });
    el.addEventListener("keydown", (e) => this.#keydown(e, el));
    el.addEventListener("keyup", (e) => this.#keyup(e));
    el.addEventListener("blur", () => this.#endKey());
    el.addEventListener("focus", () => {
      if (this.#selected !== el.dataset.id) this.emit("stop-select", { id: el.dataset.id });
    });
    el.addEventListener("click", (e) => e.stopPropagation());
    this.#handles.set(stop.id, el);
    return el;
  }

  #dragStart(e, el) {
    el.focus({ preventScroll: true });
    const id = el.dataset.id;
    const stop = this.#ramp.stops.find((s) => s.id === id);
    // Grab offset: pressing off-centre on a handle must not make it jump.
    const rect = this.track.getBoundingClientRect();
    this.#drag = { id, offset: this.#positionAt(e.clientX, rect) - stop.position, moved: false,
                   x: e.clientX, rect };
    el.classList.add("dragging");
    this.emit("stop-select", { id });
    return this.#drag;
  }

  #dragMove(e, d) {
    if (!d.moved) {
      if (Math.abs(e.clientX - d.x) < 2) return;
      d.moved = true;
      this.emit("stop-move", { id: d.id, position: this.#ramp.stops.find((s) => s.id === d.id).position, phase: "start" });
    }
    let position = Math.min(1, Math.max(0, this.#positionAt(e.clientX, d.rect) - d.offset));
    if (this.snap !== e.shiftKey) position = snapToEdge(position, this.#ramp.width);
    this.emit("stop-move", { id: d.id, position, phase: "move" });
  }

  #dragEnd(el, d) {
    this.#drag = null;
    el.classList.remove("dragging");
    if (d.moved) {
      const stop = this.#ramp.stops.find((s) => s.id === d.id);
      this.emit("stop-move", { id: d.id, position: stop ? stop.position : 0, phase: "end" });
    }
  }

  #keydown(e, el) {
    const id = el.dataset.id;
    const stops = sortStops(this.#ramp.stops);
    const i = stops.findIndex((s) => s.id === id);
    if (i < 0) return;
    const stop = stops[i];
    if (e.ctrlKey || e.metaKey) return; // leave undo/redo and save to the app
    const step = (d) => {
      e.preventDefault();
      const next = stops[Math.min(stops.length - 1, Math.max(0, i + d))];
      if (next.id !== id) this.emit("stop-select", { id: next.id });
    };
    if (e.key === "[" || (e.altKey && e.key === "ArrowLeft")) return step(-1);
    if (e.key === "]" || (e.altKey && e.key === "ArrowRight")) return step(1);
    if (e.altKey) return;
    if (e.key === "Delete" || e.key === "Backspace") {
      e.preventDefault();
      this.#endKey();
      this.emit("stop-remove", { id });
      return;
    }
    if (e.key === "+" || e.key === "=" || e.key === "Insert") {
      e.preventDefault();
      if (e.repeat) return;
      const position = midpointBeside(stops, id);
      const [r, g, b, a] = evaluate(this.#ramp, position);
      this.emit("stop-add", { position, color: formatHex({ r, g, b, a }) });
      return;
    }
    if (e.key === "Enter") {
      e.preventDefault();
      this.emit("stop-fields", { id });
      return;
    }
    const position = positionForKey(e.key, stop.position, this.#ramp.width, e.shiftKey);
    if (position === null) return;
    e.preventDefault();
    if (this.#key?.id !== id) {
      this.#endKey();
      this.#key = { id, key: e.key };
      this.emit("stop-move", { id, position: stop.position, phase: "start" });
    }
    this.emit("stop-move", { id, position, phase: "move" });
  }

  #keyup(e) {
    if (this.#key && (e.key === this.#key.key || e.key === "Shift")) this.#endKey();
  }

  #endKey() {
    if (!this.#key) return;
    const { id } = this.#key;
    this.#key = null;
    const stop = this.#ramp.stops.find((s) => s.id === id);
    this.emit("stop-move", { id, position: stop ? stop.position : 0, phase: "end" });
  }

  #render() {
    const ramp = this.#ramp;
    if (!ramp) return;
    // Roving focus: while a handle has the focus it follows the selection (keys, undo), also
    // when the focused stop itself goes (an undone add, a delete).
    const hadFocus = !!this.shadowRoot.activeElement?.classList?.contains("stop");
    const live = new Set(ramp.stops.map((s) => s.id));
    for (const [id, el] of this.#handles) {
      if (!live.has(id)) {
        el.remove();
        this.#handles.delete(id);
      }
    }
    const n = ramp.stops.length;
    const bands = new Map(stopBands(ramp).map((b) => [b.id, b]));
    ramp.stops.forEach((stop, i) => {
      const el = this.#handleFor(stop);
      el.style.left = `${stop.position * 100}%`;
      el.style.setProperty("--c", stop.color);
      const band = bands.get(stop.id);
      const where = band.shown
        ? `texel ${band.start}${band.end - band.start > 1 ? `–${band.end - 1}` : ""}`
        : `no texel at width ${ramp.width}`;
      el.classList.toggle("unreached", !band.shown);
      el.dataset.texel = band.shown ? String(band.start) : "";
      el.setAttribute("aria-valuenow", String(stop.position));
      el.setAttribute("aria-valuetext", `${stop.position.toFixed(3)}, ${where}, ${stop.color}`);
      el.setAttribute("aria-label", `Stop ${i + 1} of ${n}, ${stop.color}`);
      const selected = stop.id === this.#selected;
      el.setAttribute("aria-selected", String(selected));
      el.tabIndex = selected ? 0 : -1;
      el.title = `${stop.color} at ${stop.position.toFixed(3)} (${where})`;
      // Keep DOM order = position order, so the handles read left to right. Moving a
      // focused node would blur it, so only reorder when the order actually changed.
      if (this.lane.children[i] !== el) this.lane.insertBefore(el, this.lane.children[i] || null);
    });
    const chosen = this.#handles.get(this.#selected);
    if (hadFocus && chosen && this.shadowRoot.activeElement !== chosen) chosen.focus();
    this.#paint();
  }

  #paint() {
    const ramp = this.#ramp;
    const tw = this.#trackWidth;
    if (!ramp || !tw) return; // not laid out yet: the ResizeObserver paints when it is
    const w = Math.max(2, Math.round(tw * Math.min(devicePixelRatio, 2)));
    // Setting a canvas's size clears and reallocates it: only when it changes.
    if (this.canvas.width !== w) this.canvas.width = w;
    if (this.canvas.height !== 1) this.canvas.height = 1;
    const ctx = this.canvas.getContext("2d");
    const img = ctx.createImageData(w, 1);
    for (let x = 0; x < w; x++) {
      const c = evaluate(ramp, (x + 0.5) / w);
      for (let k = 0; k < 4; k++) img.data[x * 4 + k] = Math.round(c[k] * 255);
    }
    ctx.putImageData(img, 0, 0);
    this.#paintTicks(Math.round(tw), ramp.width);
  }

  /** Texel centres (where the table samples the ramp; a band edge moves only when a stop
   * crosses one), with every eighth boundary for counting: they depend on the widths alone. */
  #paintTicks(tw, width) {
    const key = `${tw}:${width}`;
    if (this.#ticksFor === key) return;
    this.#ticksFor = key;
    this.ticks.width = Math.max(1, tw);
    this.ticks.height = 6;
    const t = this.ticks.getContext("2d");
    t.clearRect(0, 0, tw, 6);
    if (tw / width >= 3) {
      t.fillStyle = "rgba(0,0,0,.6)";
      for (let i = 0; i < width; i++) t.fillRect(Math.round(((i + 0.5) / width) * tw) - 1, 2, 2, 4);
      t.fillStyle = "rgba(0,0,0,.35)";
      for (let i = 8; i < width; i += 8) t.fillRect(Math.round((i / width) * tw), 0, 1, 6);
    }
  }
}

customElements.define("ramp-editor", RampEditor);
