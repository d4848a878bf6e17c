// The shade-table strip: samples the ramp on the server as it changes (latest wins), separate because it owns sample scheduling.

import { api } from "../api.js";
import { toDocument } from "../ramp-math.js";
import { liveRequest } from "../schedule.js";
import { $ } from "./dom.js";
import { clearFieldErrors, showFieldError } from "./notify.js";

export function install(store) {
  const el = {
    strip: $("#strip"),
    tableInfo: $("#table-info"),
    colorSpace: $("#color-space"),
    stopsError: $("#stops-error"),
    widthError: $("#width-error"),
  };

  let sampledKey = null; // the document last asked for: the same one is not asked for twice
  let answeredSampleKey = null; // the document the strip (or its error) last answered for

  function onSampled(r) {
    answeredSampleKey = sampledKey;
    if (!r.ok) {
      sampledKey = null;
      if (!showFieldError(r.error)) el.stopsError.textContent = r.error.message;
      return;
    }
    const { doc, body, ms } = r.value;
    clearFieldErrors(el.stopsError, el.widthError);
    el.strip.texels = body.texels;
    el.strip.dataset.seq = String(r.seq);
    el.strip.dataset.stops = JSON.stringify(doc.stops);
    const space = doc.interpolation === "constant" ? "" : ` · ${el.colorSpace.selectedOptions[0].textContent}`;
    el.tableInfo.textContent = `${body.width} texels · ${doc.interpolation}${space} · ${ms} ms`;
  }

  const sampler = liveRequest(async (signal) => {
    const doc = toDocument(store.get().ramp);
    sampledKey = JSON.stringify(doc);
    const t0 = performance.now();
    const body = await api.sample(doc, { signal });
    return { doc, body, ms: Math.round(performance.now() - t0) };
  }, onSampled, { interval: 50, maxWait: 300 });

  function schedule() {
    if (JSON.stringify(toDocument(store.get().ramp)) !== sampledKey) sampler.schedule();
  }

  /** No sample in flight or waiting, and the strip has answered for the current ramp. */
  const settled = () => sampler.idle && answeredSampleKey === JSON.stringify(toDocument(store.get().ramp));

  return { schedule, settled };
}
