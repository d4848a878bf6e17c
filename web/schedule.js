// Timing helpers for live previews. No DOM.

/** Call ``fn`` at most once per ``ms``: the first call runs at once, later calls within the
 * window collapse into one trailing call with the latest arguments. ``flush()`` runs a pending
 * call now; ``cancel()`` drops it. */
export function throttle(fn, ms, { now = () => Date.now(), setTimer = setTimeout,
  clearTimer = clearTimeout } = {}) {
  let last = -Infinity;
  let timer = null;
  let pending = null;

  function run() {
    timer = null;
    last = now();
    const args = pending;
    pending = null;
    fn(...args);
  }

  function throttled(...args) {
    pending = args;
    const wait = last + ms - now();
    if (wait <= 0 && timer === null) run();
    else if (timer === null) timer = setTimer(run, Math.max(wait, 0));
  }
  throttled.flush = () => {
    if (timer !== null) {
      clearTimer(timer);
      run();
    }
  };
  /** Whether a trailing call is waiting for its timer. */
  Object.defineProperty(throttled, "pending", { get: () => timer !== null });
  throttled.cancel = () => {
    if (timer !== null) clearTimer(timer);
    timer = null;
    pending = null;
  };
  return throttled;
}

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
 * Calls are throttled to one per ``interval`` ms. While a request is in flight a new one waits
 * for it (up to ``maxWait`` ms), so a slow server still shows frames during a drag instead of
 * every request being aborted by the next; past ``maxWait`` the old one is aborted. Results
 * reach ``onResult({ok, value | error, seq})`` newest-only: a request overtaken by a newer
 * one never reports, even if its answer arrives last. ``task`` reads the current state when
 * it runs, so a deferred request always asks for the latest edit. ``idle`` is true when no
 * request is in flight and none is waiting (throttled or held back behind an in-flight one). */
export function liveRequest(task, onResult, { interval = 100, maxWait = 400,
  now = () => performance.now() } = {}) {
  const latest = latestOnly();
  let started = null; // when the newest in-flight request began
  let again = false;
  let waitTimer = null;

  const fire = throttle(async () => {
    if (started !== null && now() - started < maxWait) {
      again = true;
      if (waitTimer === null) {
        waitTimer = setTimeout(() => {
          waitTimer = null;
          if (again) fire();
        }, Math.max(0, maxWait - (now() - started)));
      }
      return;
    }
    again = false;
    if (waitTimer !== null) {
      clearTimeout(waitTimer); // this request is the one it was waiting to send
      waitTimer = null;
    }
    started = now();
    const r = await latest.run(task);
    if (r.stale) return;
    started = null;
    onResult(r);
    if (again) fire();
  }, interval);

  return {
    schedule: () => fire(),
    get seq() {
      return latest.seq;
    },
    get idle() {
      return started === null && !again && waitTimer === null && !fire.pending;
    },
  };
}
