// Timing helpers for live previews. No DOM.

/** Latest-wins async calls. ``run(task)`` aborts the previous task's AbortSignal and calls
 * ``task(signal)``; it resolves to {ok: true, value, seq} for the newest task only, and to
 * {ok: false, stale: true} for any task overtaken by a newer one, even if the older task's
 * promise settles later (a server that ignores the abort can't bring an old image back). */
export function latestOnly() {
  let seq = 0;
  let controller = null;
  return {
    get seq() {
      return seq;
    },
    abort() {
      seq++;
      if (controller) controller.abort();
      controller = null;
    },
    async run(task) {
      const mine = ++seq;
      if (controller) controller.abort();
      controller = new AbortController();
      const { signal } = controller;
      try {
        const value = await task(signal);
        if (mine !== seq) return { ok: false, stale: true, seq: mine };
        return { ok: true, value, seq: mine };
      } catch (error) {
        if (mine !== seq || error?.name === "AbortError") return { ok: false, stale: true, seq: mine };
        return { ok: false, stale: false, error, seq: mine };
      }
    },
  };
}

/** Run ``fn`` ``ms`` after the last call. */
export function debounce(fn, ms) {
  let timer = null;
  const d = (...args) => {
    clearTimeout(timer);
    timer = setTimeout(() => fn(...args), ms);
  };
  d.cancel = () => clearTimeout(timer);
  return d;
}

/** A live preview request: ``schedule()`` asks for a fresh result of ``task(signal)``.
 *
 * Requests leave at most one per ``interval`` ms (counted from when the last one left). While a
 * request is in flight a new one waits for it (up to ``maxWait`` ms), so a slow server still
 * shows frames during a drag instead of every request being aborted by the next, and leaves as
 * soon as its answer is in (or the interval allows): the server is idle only while the browser
 * takes the answer. Past ``maxWait`` the old one is aborted. Results reach
 * ``onResult({ok, value | error, seq})`` newest-only: a request overtaken by a newer one never
 * reports, even if its answer arrives last. ``task`` reads the current state when it runs, so
 * a deferred request always asks for the latest edit. ``idle`` is true when no request is in
 * flight and none is waiting. */
export function liveRequest(task, onResult, { interval = 100, maxWait = 400,
  now = () => performance.now() } = {}) {
  const latest = latestOnly();
  let inFlight = false;
  let lastStart = -Infinity; // when the last request left
  let wanted = false; // an edit no request has asked for yet
  let timer = null;

  function wake(ms) {
    if (timer !== null) clearTimeout(timer);
    timer = setTimeout(() => {
      timer = null;
      pump();
    }, Math.max(0, ms));
  }

  function pump() {
    if (!wanted) return;
    const t = now();
    // Behind the one in flight: its answer calls pump(); the timer is for maxWait.
    if (inFlight && t - lastStart < maxWait) return wake(lastStart + maxWait - t);
    if (t < lastStart + interval) return wake(lastStart + interval - t);
    wanted = false;
    if (timer !== null) clearTimeout(timer);
    timer = null;
    send();
  }

  async function send() {
    inFlight = true;
    lastStart = now();
    const r = await latest.run(task);
    if (r.stale) return;
    inFlight = false;
    onResult(r);
    pump();
  }

  return {
    schedule() {
      wanted = true;
      pump();
    },
    get seq() {
      return latest.seq;
    },
    get idle() {
      return !inFlight && !wanted && timer === null;
    },
  };
}
