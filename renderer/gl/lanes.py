"""Two render processes: a lane for small frames beside the main one, so that one client's long
render does not hold the others.

A render can't be interrupted and one process draws one job at a time: behind a 4.8M-triangle
mesh (24-38 s a render) an ordinary 128² preview waited 35.9 s. Admission by estimated time
could order the queue, but not overtake a job already drawing; and the estimate misses what
costs most on a CPU renderer (overdraw: 8,000 stacked squares take seconds at 512²). So small
frames get a process of their own: a frame is small when its G-buffer samples
(``cost.cost(params).samples``: size × MSAA × supersample²) and its mesh's triangles are both
small (a 256² frame of 200k triangles: well under a second here). What the estimate can't see
(overdraw) is learnt: a mesh whose small frame took over ``SMALL_SECONDS`` goes to the main
lane after that one. A queue of small jobs drains fast, and a big job never lands there, so a
preview waits at most a few small frames.

The small lane's GPU cache is an eighth of the main one's budget: it holds small meshes only.
The cost is a second process (~200 MB resident at start on llvmpipe) and a mesh used at both
sizes uploaded to both.
"""

from __future__ import annotations

from concurrent.futures import Future
from weakref import WeakKeyDictionary

from renderer.gl.worker import DEFAULT_CACHE_BYTES, RenderTimeoutError, RenderWorker
from renderer.render.cost import cost

#: a frame of at most this many G-buffer samples (256² × MSAA 4, a 512² draft) ...
SMALL_SAMPLES = 512 * 512
#: ... of a mesh of at most this many triangles is drawn in the small lane
SMALL_TRIANGLES = 200_000
#: a mesh whose frame took longer than this in the small lane (overdraw: stacked surfaces, each
#: shaded in full) is drawn in the main lane from then on
SMALL_SECONDS = 1.0


def is_small(mesh, params) -> bool:
    """Whether a frame's cost, known from the request and the mesh, is a small lane's."""
    return cost(params).samples <= SMALL_SAMPLES and mesh.triangles <= SMALL_TRIANGLES


class RenderLanes:
    """``RenderWorker``'s interface over two of them (``main`` and ``small``): ``render`` picks
    the lane (``is_small``), ``stop`` finds the job's lane. ``pid``, ``info`` and ``stats`` are
    the main lane's, ``stats["small_lane"]`` the small one's. ``small_lane=False``: one
    process, as before."""

    def __init__(
        self,
        max_queue: int = 16,
        gpu_cache_bytes: int = DEFAULT_CACHE_BYTES,
        timeout: float | None = None,
        start_timeout: float = 60.0,
        small_lane: bool = True,
    ):
        self.main = RenderWorker(max_queue, gpu_cache_bytes, timeout, start_timeout)
        self.small: RenderWorker | None = None
        if small_lane:
            try:
                self.small = RenderWorker(
                    max_queue, gpu_cache_bytes // 8, timeout, start_timeout, lane="small"
                )
            except BaseException:
                self.main.close()
                raise
        self._lane_of: WeakKeyDictionary[Future, RenderWorker] = WeakKeyDictionary()
        #: keys of meshes found slow in the small lane (bounded: the lane takes a mesh of
        #: SMALL_TRIANGLES at most, and a key is a content hash; cleared when it fills)
        self._slow: set[str] = set()

    def lane(self, mesh, key, params) -> RenderWorker:
        if self.small is not None and key not in self._slow and is_small(mesh, params):
            return self.small
        return self.main

    def render(self, mesh, key, table, params, timeout: float | None = None) -> Future:
        key = key or mesh.content_hash()
        worker = self.lane(mesh, key, params)
        future = worker.render(mesh, key, table, params, timeout)
        self._lane_of[future] = worker
        if worker is self.small:
            future.add_done_callback(lambda f: self._timed(key, f))
        return future

    def _timed(self, key: str, future: Future) -> None:
        """A small-lane job that took long (or ran out of time) sends its mesh to the main
        lane from then on: the estimate missed what it costs."""
        if future.cancelled():
            return
        slow = future.exception() is not None and isinstance(future.exception(), RenderTimeoutError)
        if not slow and future.exception() is None:
            slow = future.result().timings.render_ms > SMALL_SECONDS * 1000.0
        if slow:
            if len(self._slow) >= 4096:
                self._slow.clear()
            self._slow.add(key)

    def stop(self, future: Future) -> None:
        self._lane_of.get(future, self.main).stop(future)

    def close(self, timeout: float = 30.0) -> None:
        try:
            if self.small is not None:
                self.small.close(timeout)
        finally:
            self.main.close(timeout)

    def __enter__(self) -> RenderLanes:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def pid(self) -> int | None:
        return self.main.pid

    @property
    def queued(self) -> int:
        return self.main.queued + (self.small.queued if self.small is not None else 0)

    @property
    def info(self) -> dict:
        return self.main.info

    @property
    def stats(self) -> dict:
        out: dict = dict(self.main.stats)
        if self.small is not None:
            out["small_lane"] = {**self.small.stats, "pid": self.small.pid}
        return out
