// Preview rendering: server renders as the ramp/view change (latest wins) at the box's size, separate because it owns render scheduling.

import { api } from "../api.js";
import { previewSize, renderRequest } from "../render-request.js";
import { liveRequest } from "../schedule.js";
import { $ } from "./dom.js";
import { clearFieldErrors, showFieldError } from "./notify.js";

const RENDER_INTERVAL_MS = 100;
const renderKey = (body) => JSON.stringify(body);

export function install(store) {
  const el = { view: $("#view"), meshError: $("#mesh-error"), outlineError: $("#outline-error") };

  let renderSize = [512, 512];
  let renderedKey = null;
  let answeredRenderKey = null; // the request the preview (or its error) last answered for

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
    const { image, timings } = response;
    el.view.show(image.startsWith("data:") ? image : `data:image/png;base64,${image}`, { seq: r.seq, timings });
    // What the image shows, for anyone checking that the newest edit won.
    el.view.dataset.stops = JSON.stringify(body.ramp.stops);
    el.view.dataset.mesh = body.mesh;
  }

  const renderer = liveRequest(async (signal) => {
    const state = store.get();
    const body = renderRequest(state.ramp, state.view, renderSize);
    renderedKey = renderKey(body);
    el.view.busy = true;
    return { body, response: await api.render(body, { signal }) };
  }, onRendered, { interval: RENDER_INTERVAL_MS, maxWait: 400 });

  function schedule() {
    const { ramp, view } = store.get();
    if (view.mesh && renderKey(renderRequest(ramp, view, renderSize)) !== renderedKey) renderer.schedule();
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
   * reported yet counts as unfinished). */
  function settled() {
    if (!renderer.idle) return false;
    const { ramp, view } = store.get();
    if (!view.mesh) return true;
    const box = el.view.getBoundingClientRect();
    const size = previewSize(box.width, box.height, devicePixelRatio);
    return answeredRenderKey === renderKey(renderRequest(ramp, view, size));
  }

  return { schedule, settled };
}
