"""RenderWorker: GL in a child process (``renderer.gl.child``); callers get Futures.

HTTP handlers never touch GL (docs/DESIGN.md §4): they call ``worker.render(...)`` and await the
Future (``asyncio.wrap_future``). The queue is bounded; a full queue raises ``QueueFullError``
at once so the server can answer 503 with Retry-After instead of piling up work.

One dispatcher thread takes jobs off the queue and hands them, one at a time, to the render
process over a pipe, waiting on it without the GIL: the server's event loop and threads keep
running however long a render takes. The process owns the EGL context, the CelRenderer and the
GPU mesh cache. The parent keeps the set of mesh keys the child holds (the child reports it
after every job), so a mesh crosses the pipe only the first time; should the child not have it
after all, it says so and the mesh is sent.

A job past its deadline kills the process (GL calls can't be interrupted otherwise): the
Future fails with ``RenderTimeoutError`` and a new process starts before the next job. So does
a job nobody waits for any more (``stop(future)``: the request's own time ran out). Jobs
queued behind the killed one were never sent to it, so they simply run on the new process
(each still bounded by its own deadline). A process that dies under a job (a driver crash, the
OOM killer), or whose context fails its check after an error, is replaced the same way.

This module does not import moderngl; only the child process does.
"""

import contextlib
import json
import mmap
import os
import pickle
import queue
import socket
import subprocess
import sys
import threading
import time
from concurrent.futures import Future
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import TYPE_CHECKING

import numpy as np

from renderer.errors import ShadeTableError
from renderer.gl.errors import (
    GpuAllocationError,
    QueueFullError,
    RendererCrashedError,
    RenderTimeoutError,
    WorkerClosedError,
)
from renderer.gl.result import RenderResult
from renderer.proc import rss_bytes

if TYPE_CHECKING:
    from renderer.mesh import Mesh

DEFAULT_CACHE_BYTES = 512 * 1024 * 1024
#: the render process's image buffer: a 4096² RGBA image; a bigger one crosses the socket
IMAGE_BUFFER_BYTES = 4096 * 4096 * 4
#: the image buffer's pages stay after a job up to this (a 1024² image): reused as they are
IMAGE_KEEP_BYTES = 1024 * 1024 * 4
#: a mesh whose arrays hold this much goes to the render process through its mesh buffer
MESH_BUFFER_ABOVE = 1 << 20
#: the render process is replaced after a job that leaves it this far above its resident size
#: at start plus its GPU cache's budget: what no cache explains is memory it won't give back
#: (the process frees its big frames itself after each job, renderer/gl/child.py)
RECYCLE_ABOVE = 512 * 1024 * 1024

__all__ = [
    "DEFAULT_CACHE_BYTES",
    "GpuAllocationError",
    "QueueFullError",
    "RenderTimeoutError",
    "RenderWorker",
    "RendererCrashedError",
    "WorkerClosedError",
]


@dataclass
class _Job:
    future: Future
    mesh: "Mesh"
    key: str | None
    table: object
    params: object
    submitted: float
    timeout: float | None

    @property
    def deadline(self) -> float | None:
        return None if self.timeout is None else self.submitted + self.timeout


_STOP = object()
_BOOT = (
    "import json, sys; sys.path[:] = json.loads(sys.argv[1]); "
    "from renderer.gl.child import run; run(sys.argv[2:])"
)


class _Child:
    """One render process and our end of its socket.

    Started as ``python -c`` on ``renderer.gl.child.run`` rather than through
    multiprocessing's "spawn" (which would also re-run the parent's ``__main__`` in the child:
    a script without a ``__name__`` guard would start workers recursively, and the server's
    child would import uvicorn for nothing). The parent's ``sys.path`` goes along, as spawn
    would send it. Not fork: the server has threads, and a forked EGL/llvmpipe state is not
    safe to use."""

    def __init__(self, cache_bytes: int, start_timeout: float, lane: str = "main"):
        t0 = time.perf_counter()
        ours, theirs = socket.socketpair()
        # The render process's image buffer (renderer/gl/child.py): a memory file, so nothing is
        # left behind however the process ends; pages are only allocated as they are written.
        image_fd = os.memfd_create("shade-table-image")
        # ... and its mesh buffer: a mesh's arrays on their way in (renderer/gl/child.py)
        self.mesh_fd = os.memfd_create("shade-table-mesh")
        try:
            os.ftruncate(image_fd, IMAGE_BUFFER_BYTES)
            self.image_buffer = mmap.mmap(image_fd, IMAGE_BUFFER_BYTES)
            self.process = subprocess.Popen(
                [
                    sys.executable,
                    "-c",
                    _BOOT,
                    json.dumps(sys.path),
                    str(theirs.fileno()),
                    str(image_fd),
                    str(self.mesh_fd),
                    str(int(cache_bytes)),
                    str(os.getpid()),
                    f"lane={lane}",  # which one it is, in ps and /proc (renderer/gl/lanes.py)
                ],
                pass_fds=(theirs.fileno(), image_fd, self.mesh_fd),
                stdin=subprocess.DEVNULL,
            )
        except BaseException:
            os.close(self.mesh_fd)
            raise
        finally:
            theirs.close()
            os.close(image_fd)
        self.conn = Connection(ours.detach())
        self.keys: set[str] = set()
        try:
            if not self.conn.poll(start_timeout):
                raise RuntimeError(f"the render process did not start in {start_timeout:g} s")
            kind, payload = self.conn.recv()
        except (EOFError, OSError):
            self.kill()
            raise RuntimeError(
                "the render process exited while starting (exit code "
                f"{self.process.returncode}); the server log has its error"
            ) from None
        except BaseException:
            self.kill()
            raise
        if kind != "ready":
            self.kill()
            raise RuntimeError(payload)
        self.info: dict = payload
        self.start_ms = (time.perf_counter() - t0) * 1000.0
        self.start_rss = rss_bytes(self.pid) or 0

    @property
    def pid(self) -> int:
        return self.process.pid

    @property
    def exitcode(self) -> int | None:
        return self.process.poll()

    def alive(self) -> bool:
        return self.process.poll() is None

    def pack(self, mesh: "Mesh"):
        """The mesh as the job message carries it: its arrays in the mesh buffer and the rest
        pickled, ``("shared", pickle, sizes)`` (a 1M-triangle mesh's 56 MB crossed the socket
        in ~300 ms), or the mesh itself when it is small."""
        arrays: list[pickle.PickleBuffer] = []
        rest = pickle.dumps(mesh, protocol=5, buffer_callback=arrays.append)
        raws = [a.raw() for a in arrays]
        sizes = [r.nbytes for r in raws]
        if sum(sizes) < MESH_BUFFER_ABOVE:
            return mesh
        os.ftruncate(self.mesh_fd, sum(sizes))
        with mmap.mmap(self.mesh_fd, sum(sizes)) as buffer:
            at = 0
            for raw in raws:
                buffer[at : at + raw.nbytes] = raw
                at += raw.nbytes
        return ("shared", rest, sizes)

    def unpack_done(self) -> None:
        """The job that carried a mesh has its answer: the render process has copied it out,
        so the buffer's pages go back."""
        os.ftruncate(self.mesh_fd, 0)

    def image(self, shape: tuple) -> np.ndarray:
        """A copy of the image the process left in the buffer (before the next job). A big
        one's pages are then handed back (both processes map them: a 4096² image kept 64 MB
        resident in each, for good)."""
        count = int(np.prod(shape))
        image = np.frombuffer(self.image_buffer, np.uint8, count).reshape(shape).copy()
        if count > IMAGE_KEEP_BYTES:
            with contextlib.suppress(OSError, AttributeError):  # Linux: frees the memfd pages
                self.image_buffer.madvise(mmap.MADV_REMOVE, 0, count - count % mmap.PAGESIZE)
        return image

    def kill(self) -> None:
        self.process.kill()
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(10)
        self._close()

    def stop(self, timeout: float) -> None:
        try:
            self.conn.send(("stop",))
            self.process.wait(timeout)
        except (OSError, subprocess.TimeoutExpired):
            pass
        if self.alive():
            self.kill()
        else:
            self._close()

    def _close(self) -> None:
        self.conn.close()
        with contextlib.suppress(OSError):
            os.close(self.mesh_fd)
        with contextlib.suppress(BufferError):  # an image view not yet collected
            self.image_buffer.close()


class RenderWorker:
    """``RenderWorker(max_queue=16, gpu_cache_bytes=..., timeout=None)``.

    ``render(mesh, key, table, params, timeout=None) -> Future[RenderResult]``. ``timeout``
    (seconds, default the worker's) bounds queueing plus rendering: a job still queued at its
    deadline fails with ``RenderTimeoutError`` without being drawn; one still drawing at it is
    stopped (its process killed and replaced) and fails the same way. Raises ``RuntimeError``
    from the constructor when no GL context can be created.

    ``stats``: jobs ``rendered``, ``failed``, ``timed_out``, ``rejected``; ``restarts`` of the
    render process (``recycled`` of them for its memory: ``RECYCLE_ABOVE``) and ``start_ms``,
    what its last start cost.
    """

    def __init__(
        self,
        max_queue: int = 16,
        gpu_cache_bytes: int = DEFAULT_CACHE_BYTES,
        timeout: float | None = None,
        start_timeout: float = 60.0,
        lane: str = "main",
    ):
        self.lane = lane
        self.max_queue = int(max_queue)
        self.timeout = timeout
        self.start_timeout = float(start_timeout)
        self._cache_bytes = int(gpu_cache_bytes)
        self._queue: queue.Queue = queue.Queue(maxsize=self.max_queue)
        self._ready = threading.Event()
        self._startup_error: BaseException | None = None
        self._closed = False
        self._lock = threading.Lock()
        self._child: _Child | None = None
        self._stopping: set[Future] = set()
        # ``stop`` wakes the dispatcher out of its wait on the render process through this.
        self._wake_r, wake_w = os.pipe()
        self._wake_w: int | None = wake_w  # None once closed
        self.info: dict = {}
        self.stats = {
            "rendered": 0,
            "failed": 0,
            "timed_out": 0,
            "rejected": 0,
            "restarts": 0,
            "recycled": 0,
            "start_ms": 0.0,
        }
        # The dispatcher thread starts every process: on Linux a child's "die with parent"
        # signal follows the thread that started it, and this one lives as long as the worker.
        self._thread = threading.Thread(target=self._run, name="shade-table-render", daemon=True)
        self._thread.start()
        if not self._ready.wait(self.start_timeout + 5.0):
            raise RuntimeError("the render process did not start in time")
        if self._startup_error is not None:
            raise RuntimeError(str(self._startup_error)) from self._startup_error

    @property
    def queued(self) -> int:
        return self._queue.qsize()

    @property
    def pid(self) -> int | None:
        """The render process's id (None between a kill and its replacement)."""
        child = self._child
        return None if child is None else child.pid

    def render(self, mesh, key, table, params, timeout: float | None = None) -> Future:
        timeout = self.timeout if timeout is None else timeout
        fut: Future = Future()
        job = _Job(
            fut,
            mesh,
            key,
            table,
            params,
            time.perf_counter(),
            None if timeout is None else float(timeout),
        )
        with self._lock:
            if self._closed:
                raise WorkerClosedError("the render worker is closed")
            try:
                self._queue.put_nowait(job)
            except queue.Full:
                self.stats["rejected"] += 1
                raise QueueFullError(
                    f"the render queue is full ({self.max_queue} waiting); try again shortly",
                    "queue",
                ) from None
        return fut

    def stop(self, future: Future) -> None:
        """Give up a job whose answer nobody waits for: a queued one is dropped; one being
        drawn is stopped (its process killed and replaced) and fails with
        ``RenderTimeoutError``. A finished job is left alone."""
        if future.cancel() or future.done():
            return
        with self._lock:
            if self._wake_w is None:  # closed
                return
            self._stopping.add(future)
            os.write(self._wake_w, b"x")

    def close(self, timeout: float = 30.0) -> None:
        """Finish queued jobs, stop the render process."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._queue.put(_STOP)
        self._thread.join(timeout)
        child = self._child
        if self._thread.is_alive() and child is not None:
            child.kill()  # a render still running past the grace period
            self._thread.join(10)

    def __enter__(self) -> "RenderWorker":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the dispatcher thread --------------------------------------------------------------

    def _run(self) -> None:
        try:
            self._start_child()
        except BaseException as e:  # reported by the constructor
            self._startup_error = e
            self._close_wake()
            self._ready.set()
            return
        self._ready.set()
        try:
            while True:
                job = self._queue.get()
                if job is _STOP:
                    break
                self._one(job)
                self._recycle_if_bloated()
                if self._child is None and not self._closed:
                    self._restart()
        finally:
            if self._child is not None:
                self._child.stop(10.0)
                self._child = None
            self._close_wake()

    def _close_wake(self) -> None:
        with self._lock:
            assert self._wake_w is not None  # the dispatcher closes it once, as it ends
            os.close(self._wake_r)
            os.close(self._wake_w)
            self._wake_w = None

    def _start_child(self) -> None:
        self._child = _Child(self._cache_bytes, self.start_timeout, self.lane)
        self.info = self._child.info
        self.stats["start_ms"] = round(self._child.start_ms, 1)

    def _restart(self) -> None:
        """Replace a killed or dead process now, so the next job does not wait for it. A
        failure here is left for that job to report."""
        try:
            self._start_child()
            self.stats["restarts"] += 1
        except Exception:
            self._child = None

    def _recycle_if_bloated(self) -> None:
        """Stop a render process that holds more than its start, its GPU cache and
        ``RECYCLE_ABOVE`` together (it is replaced before the next job, like a killed one)."""
        child = self._child
        if child is None:
            return
        rss = rss_bytes(child.pid)
        if rss is not None and rss > child.start_rss + self._cache_bytes + RECYCLE_ABOVE:
            child.stop(10.0)
            self._child = None
            self.stats["recycled"] += 1

    def _drop_child(self) -> None:
        if self._child is not None:
            self._child.kill()
            self._child = None

    def _one(self, job: _Job) -> None:
        try:
            self._one_job(job)
        finally:
            with self._lock:
                self._stopping.discard(job.future)

    def _one_job(self, job: _Job) -> None:
        if not job.future.set_running_or_notify_cancel():
            return
        start = time.perf_counter()
        deadline = job.deadline
        if deadline is not None and start > deadline:
            self.stats["timed_out"] += 1
            job.future.set_exception(
                RenderTimeoutError("the render waited in the queue past its time limit", "timeout")
            )
            return
        try:
            image, timings, info = self._exchange(job)
        except BaseException as e:  # delivered through the future
            self.stats["timed_out" if isinstance(e, RenderTimeoutError) else "failed"] += 1
            job.future.set_exception(e)
            return
        end = time.perf_counter()
        timings.ipc_ms = max((end - start) * 1000.0 - timings.render_ms, 0.0)
        timings.queue_ms = (start - job.submitted) * 1000.0
        timings.total_ms = (end - job.submitted) * 1000.0
        self.stats["rendered"] += 1
        job.future.set_result(RenderResult(image, timings, info))

    def _exchange(self, job: _Job) -> tuple:
        key = job.key or job.mesh.content_hash()
        child = self._live_child()
        send_mesh = key not in child.keys
        retried = False
        while True:
            mesh = child.pack(job.mesh) if send_mesh else None
            job_msg = ("render", key, mesh, job.table, job.params)
            try:
                child.conn.send(job_msg)
            except OSError:
                # It died while idle (nothing of this job reached it): run the job on a new one.
                self._drop_child()
                if retried:
                    raise RendererCrashedError(
                        "the render process keeps stopping; try again shortly", None
                    ) from None
                retried = send_mesh = True
                child = self._live_child()
                continue
            reply = self._wait(child, job)
            if send_mesh:
                child.unpack_done()
            if reply[0] == "miss" and not send_mesh:
                send_mesh = True
                continue
            break
        if reply[0] == "ok":
            _, image, timings, info, keys = reply
            child.keys = set(keys)
            if isinstance(image, tuple):  # ("shared", shape): in the image buffer
                image = child.image(image[1])
            return image, timings, info
        _, exc, keys, healthy = reply
        child.keys = set(keys)
        if not healthy:
            self._drop_child()
            if not isinstance(exc, ShadeTableError):
                raise RendererCrashedError(
                    "the renderer failed and was restarted; try again", None
                ) from exc
        raise exc

    def _live_child(self) -> _Child:
        if self._child is not None and not self._child.alive():
            self._drop_child()
        if self._child is None:
            self._restart()
            if self._child is None:
                raise RendererCrashedError(
                    "the render process could not be started; try again shortly"
                )
        return self._child

    def _wait(self, child: _Child, job: _Job) -> tuple:
        deadline = job.deadline
        while True:
            with self._lock:
                stopped = job.future in self._stopping
            if stopped:
                self._drop_child()
                raise RenderTimeoutError(
                    "the render was stopped: its request ran out of time", "timeout"
                )
            remaining = None if deadline is None else deadline - time.perf_counter()
            if remaining is not None and remaining <= 0:
                self._drop_child()
                raise RenderTimeoutError(
                    f"the render took longer than its {job.timeout:g} s limit and was stopped",
                    "timeout",
                )
            try:
                ready = wait([child.conn, self._wake_r], remaining)
                if child.conn in ready:
                    return child.conn.recv()
            except (EOFError, OSError):
                self._drop_child()
                code = child.exitcode
                how = f"killed by signal {-code}" if code and code < 0 else f"exit code {code}"
                raise RendererCrashedError(
                    f"the render process stopped while drawing ({how}); a new one is starting, "
                    "try again",
                    None,
                ) from None
            if self._wake_r in ready:
                os.read(self._wake_r, 64)
