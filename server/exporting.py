"""Exports under one deadline, where they can be stopped: ramp files are written in export
processes of their own, never in the server's.

A writer is pure numpy and Pillow, so a thread can't be interrupted while it runs; the cost
check (``renderer.formats.cost``) refuses what is over budget before anything starts, and the
deadline catches the rest: an export not done within ``export_timeout_s`` (waiting for a free
process included) gets 503 ``export_timeout``, and the process writing it is killed, so a
runaway writer costs no more CPU than its deadline. A new process takes its place on the
next export.

``ExportRunner.run`` blocks its caller (a thread of the request's threadpool, never the event
loop) until the file comes back. The processes are spawned (no copy of the server's threads
or sockets), run at a lower CPU priority than the server and exit within a second of it.
"""

import atexit
import contextlib
import logging
import multiprocessing
import os
import threading
import time
from multiprocessing.connection import Connection

from renderer.errors import BusyError, ShadeTableError

log = logging.getLogger("shade_table.server")
STARTUP_TIMEOUT_S = 60.0


class ExportTimeoutError(BusyError):
    """The export was not written within its deadline; the process writing it was stopped."""

    code = "export_timeout"


def _serve(conn: Connection, parent_pid: int) -> None:
    """An export process: jobs in, files (or the error, as class, message and field) out."""
    from renderer import formats

    with contextlib.suppress(OSError):
        os.nice(10)  # renders and requests first
    threading.Thread(target=_exit_when_orphaned, args=(parent_pid,), daemon=True).start()
    conn.send(("ready",))  # imported: jobs from now on run at once
    while True:
        try:
            docs, name, values = conn.recv()
        except (EOFError, OSError):
            return
        try:
            reply: tuple = ("ok", formats.export(docs, name, values))
        except ShadeTableError as exc:
            reply = ("error", type(exc), exc.message, exc.field)
        except Exception as exc:  # a bug: the server logs it and answers 500
            reply = ("crash", f"{type(exc).__name__}: {exc}")
        conn.send(reply)


def _exit_when_orphaned(parent_pid: int) -> None:
    """Gone within a second of the server, even mid-export. (Not PR_SET_PDEATHSIG: that fires
    when the *thread* that started the process ends, and these are started from request
    threads, which the threadpool retires when idle.)"""
    while os.getppid() == parent_pid:
        time.sleep(1.0)
    os._exit(0)


class _Process:
    def __init__(self) -> None:
        ctx = multiprocessing.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(
            target=_serve, args=(child, os.getpid()), name="shade-table-export", daemon=True
        )
        self.process.start()
        child.close()

    def ready(self) -> None:
        """Wait for the process's imports (a second or two), which no export's deadline
        counts."""
        if not self.conn.poll(STARTUP_TIMEOUT_S) or self.conn.recv() != ("ready",):
            self.kill()
            raise RuntimeError("the export process did not start")

    def kill(self) -> None:
        self.process.kill()
        self.process.join(5)
        self.conn.close()


class ExportRunner:
    def __init__(self, processes: int):
        self._slots = threading.BoundedSemaphore(processes)
        self._idle: list[_Process] = []
        self._lock = threading.Lock()

    def run(self, docs: list[dict], name: str, values: dict, timeout: float) -> bytes:
        """The file, or the writer's own error, or ``ExportTimeoutError`` past ``timeout``."""
        deadline = time.monotonic() + timeout
        if not self._slots.acquire(timeout=timeout):
            raise self._late(timeout, "every export process stayed busy")
        try:
            return self._run(docs, name, values, deadline, timeout)
        finally:
            self._slots.release()

    def _run(self, docs, name, values, deadline: float, timeout: float) -> bytes:
        started = time.monotonic()
        worker = self._take()
        deadline += time.monotonic() - started  # a process started for it: not its time
        try:
            worker.conn.send((docs, name, values))
            if not worker.conn.poll(max(0.0, deadline - time.monotonic())):
                worker.kill()
                raise self._late(timeout, f"the {name} export was still being written")
            reply = worker.conn.recv()
        except (EOFError, OSError, BrokenPipeError):
            worker.kill()  # died under the job (the OOM killer, a crash in a library)
            raise RuntimeError(f"the export process died writing a {name} file") from None
        self._give(worker)
        if reply[0] == "ok":
            return reply[1]
        if reply[0] == "error":
            raise _error(*reply[1:])
        raise RuntimeError(f"the {name} export failed: {reply[1]}")

    @staticmethod
    def _late(timeout: float, what: str) -> ExportTimeoutError:
        return ExportTimeoutError(
            f"{what} after {timeout:g} s, the limit (export_timeout_s); it was stopped", "format"
        )

    def _take(self) -> _Process:
        with self._lock:
            while self._idle:
                worker = self._idle.pop()
                if worker.process.is_alive():
                    return worker
                worker.kill()
        worker = _Process()
        worker.ready()
        return worker

    def warm(self, processes: int) -> None:
        """Start ``processes`` in the background, so the first exports find them ready."""

        def start() -> None:
            for _ in range(processes):
                try:
                    worker = _Process()
                    worker.ready()
                except Exception:
                    log.exception("an export process did not start")
                    return
                self._give(worker)

        threading.Thread(target=start, name="shade-table-export-start", daemon=True).start()

    def _give(self, worker: _Process) -> None:
        with self._lock:
            self._idle.append(worker)

    def close(self) -> None:
        with self._lock:
            idle, self._idle = self._idle, []
        for worker in idle:
            worker.kill()


def _error(cls: type, message: str, field: str | None) -> ShadeTableError:
    try:
        exc = cls(message, field)
    except Exception:  # a subclass with other arguments: its base carries the same words
        exc = ShadeTableError(message, field)
    return exc if isinstance(exc, ShadeTableError) else ShadeTableError(message, field)


_runner: ExportRunner | None = None
_runner_lock = threading.Lock()


def runner(processes: int) -> ExportRunner:
    """The export processes of this server process, started on the first export (every app
    in the process shares them; the first one's ``export_workers`` sets their number)."""
    global _runner
    with _runner_lock:
        if _runner is None:
            _runner = ExportRunner(processes)
            _runner.warm(processes)
            atexit.register(_runner.close)
        return _runner
