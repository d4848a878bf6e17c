"""Draining: on SIGTERM a server finishes the renders it took, refuses new ones, then exits.

Behind a load balancer a node is stopped with SIGTERM (a deploy, a scale-down). uvicorn's own
answer is to close its listening socket at once and wait for open requests; a render sent in
the meantime would find the port closed, and one arriving on a kept-alive connection could be
cut. Here the first SIGTERM only sets ``RenderService.draining``: the port stays open, every
new render request is answered at once with 503 ``draining`` and ``Retry-After`` (and
``Connection: close``, so the client reconnects, through the balancer, to another node), and
``/api/health`` says the node is not ready. Once the admitted renders are answered, or
``shutdown_grace_s`` has passed, uvicorn's shutdown runs as usual (its graceful timeout bounds
whatever else is open), the lifespan closes the render process, and the process exits. A
second SIGTERM skips the wait.

The handler is installed by the app's lifespan, on top of the one uvicorn installed, so it
works however uvicorn was started: ``shade-table serve`` (one process or ``--workers N``, whose
supervisor passes SIGTERM to each worker) or ``uvicorn --factory server.serve:app_factory``.
"""

import asyncio
import contextlib
import logging
import signal
import threading
import time
from collections.abc import Callable

from server.errors import domain_error_response
from server.rendering import Draining, RenderService

log = logging.getLogger("shade_table.server")

RENDER_PATH = "/api/render"
POLL_S = 0.05


def _is_render(scope) -> bool:
    path = scope.get("path", "")
    return scope.get("method") == "POST" and (
        path == RENDER_PATH or path.startswith(RENDER_PATH + "/")
    )


class RenderAdmission:
    """ASGI middleware: every render request passes ``RenderService.admitted()`` before its
    body is read, so a whole request (a sheet's or a turntable's every frame) is admitted once
    and counted until it is answered."""

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        renderer = getattr(scope["app"].state, "renderer", None) if "app" in scope else None
        if scope["type"] != "http" or renderer is None or not _is_render(scope):
            await self.app(scope, receive, send)
            return
        with contextlib.ExitStack() as admission:
            try:
                admission.enter_context(renderer.admitted())
            except Draining as exc:
                response = domain_error_response(exc, scope["app"].state.settings)
                response.headers["Connection"] = "close"
                await response(scope, receive, send)
                return
            await self.app(scope, receive, send)


def drain_on_sigterm(renderer: RenderService, grace_s: float) -> Callable[[], None]:
    """Install the draining SIGTERM handler over the current one -> a function that puts the
    previous one back. A no-op outside the main thread or without a server's handler to hand
    over to (a test client, a plain script)."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous = signal.getsignal(signal.SIGTERM)
    if not callable(previous):
        return lambda: None
    loop = asyncio.get_running_loop()
    tasks: set[asyncio.Task] = set()  # the loop keeps only weak references to tasks

    def start_finish(sig: int) -> None:
        task = loop.create_task(finish(sig))
        tasks.add(task)
        task.add_done_callback(tasks.discard)

    async def finish(sig: int) -> None:
        deadline = time.monotonic() + grace_s
        while renderer.in_flight and time.monotonic() < deadline:
            await asyncio.sleep(POLL_S)
        if renderer.in_flight:
            log.warning(
                "%d render(s) still running after %g s; stopping anyway",
                renderer.in_flight,
                grace_s,
            )
        previous(sig, None)

    def on_sigterm(sig: int, frame) -> None:
        if renderer.draining:  # a second SIGTERM: stop waiting
            previous(sig, frame)
            return
        renderer.draining = True
        log.warning(
            "SIGTERM: draining, %d render(s) in flight; new renders get 503", renderer.in_flight
        )
        loop.call_soon_threadsafe(start_finish, sig)

    signal.signal(signal.SIGTERM, on_sigterm)

    def uninstall() -> None:
        if signal.getsignal(signal.SIGTERM) is on_sigterm:
            signal.signal(signal.SIGTERM, previous)

    return uninstall
