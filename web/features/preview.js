// Preview rendering: server renders as the ramp/view change (latest wins) at the box's size, separate because it owns render scheduling.
//
// While the preview is dragged (orbit, light; the light widget too) frames are asked for as
// `quality: "draft"` (no multisampling or supersampling) at half the resolution
// (render-request.js draftRequest; the browser scales them up), several times cheaper on a CPU
// renderer, and the release asks for the full frame of where the drag stopped.

import { api } from "../api.js";
import { draftRequest, previewSize, renderRequest } from "../render-request.js";
import { liveRequest } from "../schedule.js";
import { $ } from "./dom.js";
import { clearFieldErrors, showFieldError } from "./notify.js";

// At most one request is in flight (liveRequest), so the server's pace sets the frame rate; the
// interval only caps it when the server is fast (25 frames a second).
const RENDER_INTERVAL_MS = 40;
const renderKey = (body) => JSON.stringify(body);

export function install(store) {
  const el = { view: $("#view"), meshError: $("#mesh-error"), outlineError: $("#outline-error") };

  let renderSize = [512, 512];
  let renderedKey = null;
  let answeredRenderKey = null; // the request the preview (or its error) last answered for
  let dragging = false; // a preview drag is under way: frames are drafts

  /** The render request for the current state: while dragging, a draft at a smaller size. */
  function requestBody(size = renderSize) {
    const { ramp, view } = store.get();
    return dragging ? draftRequest(ramp, view, size) : renderRequest(ramp, view, size);
  }

  function onRendered(r) {
    answeredRenderKey = renderedKey;
    el.view.busy = false;
    if (!r.ok) {
      renderedKey = null;
      if (!showFieldError(r.error)) el.view.error = r.error.message;
      return;
    }
    clearFieldErrors(el.meshError, el.outlineError);
    const { body, response } = r.value;
    const { image, timings, media_type: type } = response;
    const src = image.startsWith("data:") ? image : `data:${type};base64,${image}`;
    el.view.show(src, { seq: r.seq, timings });
    // What the image shows, for anyone checking that the newest edit won.
    el.view.dataset.stops = JSON.stringify(body.ramp.stops);
    el.view.dataset.mesh = body.mesh;
    el.view.dataset.quality = body.quality ?? "full";
    // Measurement hook (bench/bench_editor.py): the request an image answered and when it
    // reached the screen (the first animation frame after it decoded).
    el.view.image.decode().then(() => requestAnimationFrame((at) => {
      if (el.view.image.src !== src) return;
      el.view.dispatchEvent(new CustomEvent("preview-frame", { detail: { body, at, timings } }));
    }), () => {});
  }

  const renderer = liveRequest(async (signal) => {
    const body = requestBody();
    renderedKey = renderKey(body);
    el.view.busy = true;
    return { body, response: await api.render(body, { signal }) };
  }, onRendered, { interval: RENDER_INTERVAL_MS, maxWait: 400 });

  function schedule() {
    if (store.get().view.mesh && renderKey(requestBody()) !== renderedKey) renderer.schedule();
  }

  for (const [target, gesture] of [[el.view, "orbit"], [el.view, "light-drag"], [$("#light-widget"), "light-aim"]]) {
    target.addEventListener(gesture, (e) => {
      if (e.detail.phase === "start") dragging = true;
      if (e.detail.phase !== "end") return;
      dragging = false;
      schedule(); // the full frame, even when the last move's draft was for the same view
    });
  }

  new ResizeObserver(([entry]) => {
    const { width, height } = entry.contentRect;
    const next = previewSize(width, height, devicePixelRatio);
    if (next[0] !== renderSize[0] || next[1] !== renderSize[1]) {
      renderSize = next;
      schedule();
    }
  }).observe(el.view);

  /** No render in flight or waiting, and the preview has answered for the current ramp and view
   * at the preview's current size (measured here, so a resize the ResizeObserver hasn't
   * reported yet counts as unfinished), at full quality unless a drag is under way. */
  function settled() {
    if (!renderer.idle) return false;
    if (!store.get().view.mesh) return true;
    const box = el.view.getBoundingClientRect();
    const size = previewSize(box.width, box.height, devicePixelRatio);
    return answeredRenderKey === renderKey(requestBody(size));
  }

  return { schedule, settled };
}
