"""RenderWorker: one thread owns the GL context and the CelRenderer; callers get Futures.

HTTP handlers never touch GL (DESIGN.md §4): they call ``worker.render(...)`` and await the
Future (``asyncio.wrap_future``). The queue is bounded; a full queue raises ``QueueFullError``
at once so the server can answer 503 with Retry-After instead of piling up work.

This module does not import moderngl; the thread imports the pipeline when it starts, so the
server can import the error types without GL.
"""

import queue
import threading
import time
from concurrent.futures import Future
from dataclasses import dataclass

from renderer.errors import LimitError

DEFAULT_CACHE_BYTES = 512 * 1024 * 1024


class QueueFullError(LimitError):
    """The render queue is full: try again shortly (HTTP 503 + Retry-After)."""

    code = "queue_full"


class RenderTimeoutError(LimitError):
    """The render did not start (or finish) within its time limit."""

    code = "render_timeout"


class WorkerClosedError(RuntimeError):
    pass


@dataclass
class _Job:
    future: Future
    mesh: object
    key: str | None
    table: object
    params: object
    submitted: float
    deadline: float | None


_STOP = object()


class RenderWorker:
    """``RenderWorker(max_queue=16, gpu_cache_bytes=..., timeout=None)``.

    ``render(mesh, key, table, params, timeout=None) -> Future[RenderResult]``. ``timeout``
    (seconds, default the worker's) bounds queueing plus rendering: a job still queued at its
    deadline fails with ``RenderTimeoutError`` without being drawn; one that finishes past it
    fails too (GL calls can't be interrupted, but the caller is not handed a stale answer).
    Raises ``RuntimeError`` from the constructor when no GL context can be created.
    """

    def __init__(self, max_queue: int = 16, gpu_cache_bytes: int = DEFAULT_CACHE_BYTES,
                 timeout: float | None = None, start_timeout: float = 60.0):
        self.max_queue = int(max_queue)
        self.timeout = timeout
        self._queue: queue.Queue = queue.Queue(maxsize=self.max_queue)
        self._ready = threading.Event()
        self._startup_error: BaseException | None = None
        self._closed = False
        self._lock = threading.Lock()
        self.info: dict = {}
        self.stats = {"rendered": 0, "failed": 0, "timed_out": 0, "rejected": 0}
        self._thread = threading.Thread(target=self._run, args=(gpu_cache_bytes,),
                                        name="shade-table-render", daemon=True)
        self._thread.start()
        if not self._ready.wait(start_timeout):
            raise RuntimeError("the render thread did not start in time")
        if self._startup_error is not None:
            raise RuntimeError(str(self._startup_error)) from self._startup_error

    @property
    def queued(self) -> int:
        return self._queue.qsize()

    def render(self, mesh, key, table, params, timeout: float | None = None) -> Future:
        timeout = self.timeout if timeout is None else timeout
        now = time.perf_counter()
        fut: Future = Future()
        job = _Job(fut, mesh, key, table, params, now,
                   None if timeout is None else now + float(timeout))
        with self._lock:
            if self._closed:
                raise WorkerClosedError("the render worker is closed")
            try:
                self._queue.put_nowait(job)
            except queue.Full:
                self.stats["rejected"] += 1
                raise QueueFullError(f"the render queue is full ({self.max_queue} waiting); "
                                     "try again shortly", "queue") from None
        return fut

    def close(self, timeout: float = 30.0) -> None:
        """Finish queued jobs, stop the thread and release the context."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._queue.put(_STOP)
        self._thread.join(timeout)

    def __enter__(self) -> "RenderWorker":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the render thread ------------------------------------------------------------------

    def _run(self, cache_bytes: int) -> None:
        try:
            from renderer.gl.context import create_context, renderer_info
            from renderer.gl.pipeline import CelRenderer

            ctx = create_context()
            renderer = CelRenderer(ctx, cache_bytes)
            self.info = renderer_info(ctx)
        except BaseException as e:
            self._startup_error = e
            self._ready.set()
            return
        self._ready.set()
        try:
            while True:
                job = self._queue.get()
                if job is _STOP:
                    break
                self._one(renderer, job)
        finally:
            renderer.release()
            ctx.release()

    def _one(self, renderer, job: _Job) -> None:
        if not job.future.set_running_or_notify_cancel():
            return
        start = time.perf_counter()
        if job.deadline is not None and start > job.deadline:
            self.stats["timed_out"] += 1
            job.future.set_exception(RenderTimeoutError(
                "the render waited in the queue past its time limit", "timeout"))
            return
        try:
            result = renderer.render(job.mesh, job.key, job.table, job.params)
        except BaseException as e:
            self.stats["failed"] += 1
            job.future.set_exception(e)
            return
        end = time.perf_counter()
        if job.deadline is not None and end > job.deadline:
            self.stats["timed_out"] += 1
            job.future.set_exception(RenderTimeoutError(
                f"the render took {1000 * (end - job.submitted):.0f} ms, past its time limit",
                "timeout"))
            return
        result.timings["queue"] = (start - job.submitted) * 1000.0
        result.timings["total"] = (end - job.submitted) * 1000.0
        self.stats["rendered"] += 1
        job.future.set_result(result)
