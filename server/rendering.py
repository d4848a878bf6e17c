"""The bridge from async handlers to the GL render worker.

Handlers never touch GL: they hand (mesh, key, table, params) to the worker, whose render
process owns the context, and await the future (wrapped, so the event loop never waits on the
pipe) with the per-render timeout. A full queue is the worker's ``QueueFullError`` (503 +
Retry-After); a render past its time is stopped by the worker and is a 503 ``render_timeout``.
``/api/health`` reports the worker's ``stats``, among them its process ``restarts`` and what
the last start cost (``start_ms``), and the small-frames lane's as ``stats.small_lane``.
"""

import asyncio
import contextlib
import logging

from renderer.errors import BusyError
from renderer.gl.lanes import RenderLanes
from renderer.gl.worker import RenderTimeoutError, WorkerClosedError
from server.settings import Settings

log = logging.getLogger("shade_table.server")


class RendererUnavailable(BusyError):
    """No GL context on this machine, or renders turned off; the rest of the API works."""

    code = "renderer_unavailable"


class ShuttingDown(BusyError):
    """The worker closed under a request in flight: another process may answer a retry."""

    code = "shutting_down"


class Draining(BusyError):
    """The server got SIGTERM: it finishes the renders it took and takes no new ones."""

    code = "draining"


class RenderService:
    def __init__(self, settings: Settings):
        self.settings = settings
        self.worker: RenderLanes | None = None
        self.error: str | None = None
        # Render requests admitted and not yet answered, and whether new ones are refused
        # (server/drain.py); touched only on the event loop.
        self.in_flight = 0
        self.draining = False

    @contextlib.contextmanager
    def admitted(self):
        """One render request, start to answer: refused while draining, else counted."""
        if self.draining:
            raise Draining(
                f"server {self.settings.node} is shutting down and takes no new "
                "renders: send it again (another server will answer)"
            )
        self.in_flight += 1
        try:
            yield
        finally:
            self.in_flight -= 1

    def start(self) -> None:
        if not self.settings.renderer:
            self.error = "the renderer is turned off (SHADE_TABLE_RENDERER=0)"
            return
        try:
            # a second render process for small frames (renderer/gl/lanes.py)
            self.worker = RenderLanes(
                max_queue=self.settings.max_queue, gpu_cache_bytes=self.settings.gpu_cache_bytes
            )
        except Exception as exc:  # no EGL, no GPU driver...: serve everything but renders
            self.error = f"{type(exc).__name__}: {exc}"
            log.warning("render worker not started: %s", self.error)

    def close(self) -> None:
        if self.worker is not None:
            try:
                self.worker.close()
            finally:
                self.worker = None

    def info(self) -> dict:
        if self.worker is None:
            return {"renderer": None, "renderer_error": self.error}
        return {**self.worker.info, "queued": self.worker.queued, "stats": dict(self.worker.stats)}

    async def render(self, mesh, key: str, table, params):
        """-> RenderResult, its timings filled in by the render process and the worker."""
        if self.worker is None:
            raise RendererUnavailable(f"rendering is unavailable on this server: {self.error}")
        timeout = self.settings.render_timeout_s
        try:
            future = self.worker.render(mesh, key, table, params, timeout=timeout)
        except WorkerClosedError as exc:  # the server is shutting down
            raise ShuttingDown(str(exc)) from None
        try:
            # A little slack over the worker's own deadline: it stops the late job and fails the
            # future itself; this only guards against a worker that stopped answering.
            result = await asyncio.wait_for(asyncio.wrap_future(future), timeout + 1.0)
        except asyncio.CancelledError:
            # The request gave up (its whole-request budget ran out): a render nobody will
            # read must not keep the GL process from the next client.
            self.worker.stop(future)
            raise
        except TimeoutError:
            self.worker.stop(future)
            raise RenderTimeoutError(
                f"the render took longer than {self.settings.render_timeout_s:g} s"
            ) from None
        return result
