"""The render process: it owns the EGL context, the CelRenderer and the GPU mesh cache.

``RenderWorker`` starts it as a fresh interpreter (``run``; the server has threads, so no fork)
and talks to it over one socket, one job at a time. GL work in its own process holds no lock the
server needs (moderngl keeps the GIL through ``ctx.finish()`` and reads), and a render that
can't be interrupted can still be stopped: the parent kills this process.

Messages are pickled tuples:

- to the parent at start: ``("ready", renderer_info)`` or ``("failed", message)``
- from the parent: ``("render", key, mesh_or_None, table, params)`` or ``("stop",)``. The mesh
  is None when the parent believes it is cached here, and ``("shared", pickle, sizes)`` when
  its arrays are in the mesh buffer (below).
- replies: ``("ok", image, timings, info, keys)``, ``("miss", keys)`` (the mesh was not sent
  and is not cached: send it) or ``("error", exception, keys, healthy)``; ``keys`` are the
  GPU cache's keys after the job, so the parent knows what it need not send again. ``image``
  is ``("shared", shape)`` when the pixels are in the image buffer (below), else the array.

The image buffer is a memory file the parent makes and hands over at start (a file descriptor,
mapped by both): the pixels of a finished render are copied into it once instead of pickled
through the socket (1-2 ms at 512², several times that on a busy machine). One job at a time,
so the parent has copied them out before it sends the next job. An image too big for it goes
through the socket. A big mesh comes in the same way through a second memory file, the mesh
buffer: its arrays copied in once by the parent and out once here (pickle protocol 5's
out-of-band buffers), where the socket took ~300 ms for a 1M-triangle mesh.

After a failed job the error flag is cleared and a small probe render checks the context; if
it fails the reply says ``healthy=False`` and this process exits, so the parent starts a new
one instead of letting a poisoned context answer the next client.

This module imports no GL at import time: the parent imports it to name the target.
"""

import contextlib
import mmap
import pickle
import signal
import sys
import traceback

import numpy as np

from renderer.errors import ShadeTableError
from renderer.gl.errors import RenderFailedError
from renderer.proc import die_with_parent, give_back_heap

#: G-buffers and output targets above this are freed after their job: smaller ones are kept
#: for the ramp-drag fast path (a 1024² frame with MSAA 4: 96 MiB); a 4096² one (1.6 GB at
#: MSAA 4) stayed resident, ~2.2 GB of RSS after one render
KEEP_FRAME_BYTES = 128 * 1024 * 1024
PROBE_KEY = "shade-table:probe"
PROBE_SIZE = 16
PROBE_COLOR = (255, 0, 0)  # a one-texel red table: every lit pixel of the probe is red


def run(argv: list[str]) -> None:
    """The entry point: ``run([socket fd, image buffer fd, mesh buffer fd, cache bytes, parent
    pid, "lane=<name>"])`` (the lane only labels the process)."""
    fd, image_fd, mesh_fd, cache_bytes, parent_pid = (int(a) for a in argv[:5])
    # Ctrl-C in a terminal reaches the whole process group; the parent decides when to stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from multiprocessing.connection import Connection

    with mmap.mmap(image_fd, 0) as image_buffer:
        main(Connection(fd), image_buffer, mesh_fd, cache_bytes, parent_pid)


def main(conn, image_buffer, mesh_fd: int, cache_bytes: int, parent_pid: int) -> None:
    die_with_parent(parent_pid)
    try:
        from renderer.gl.context import create_context, renderer_info
        from renderer.gl.pipeline import CelRenderer

        ctx = create_context()
        renderer = CelRenderer(ctx, cache_bytes)
        info = renderer_info(ctx)
        # The probe compiles the default programs now, so their cost (half a second on
        # llvmpipe) is part of the start, not of the first client's render after a restart.
        if not probe(renderer):
            raise RuntimeError("the new GL context could not draw a test image")
    except BaseException as e:  # any reason is reported to the parent as text
        conn.send(("failed", str(e) or type(e).__name__))
        return
    conn.send(("ready", info))
    try:
        serve(conn, renderer, image_buffer, mesh_fd)
    finally:
        with contextlib.suppress(Exception):
            renderer.release()
            ctx.release()


def serve(conn, renderer, image_buffer, mesh_fd: int) -> None:
    while True:
        try:
            msg = conn.recv()
            if msg[0] == "render" and isinstance(msg[2], tuple):
                msg = (*msg[:2], unpack(mesh_fd, *msg[2][1:]), *msg[3:])
        except (EOFError, OSError):  # the parent is gone
            return
        except Exception as e:  # a job that does not unpickle here
            conn.send(
                (
                    "error",
                    RenderFailedError(f"the render job could not be read: {e}"),
                    renderer.cache.keys(),
                    True,
                )
            )
            continue
        if msg[0] == "stop":
            return
        _, key, mesh, table, params = msg
        reply = run_job(renderer, key, mesh, table, params)
        sent = mesh is not None
        del msg, mesh  # the GPU cache holds what it needs of the mesh
        if renderer.release_frames(KEEP_FRAME_BYTES):
            # Mesa keeps the last draw's textures bound in its state until the next draw:
            # released, a 4096² G-buffer stayed resident (1.4 GB) until the probe's 16² draw
            # rebinds them (then the process was back at its start, 213 MB)
            probe(renderer)
            sent = True
        if sent:
            give_back_heap()  # freed targets, a new mesh's arrays: back to the system
        if reply[0] == "ok" and reply[1].nbytes <= len(image_buffer):
            image = reply[1]
            np.frombuffer(image_buffer, np.uint8, image.size).reshape(image.shape)[...] = image
            reply = ("ok", ("shared", image.shape), *reply[2:])
        conn.send(reply)
        if reply[0] == "error" and not reply[3]:
            return  # the context is bad: exit, the parent starts a new process


def unpack(mesh_fd: int, rest: bytes, sizes: list[int]):
    """A mesh the parent put in the mesh buffer (``RenderWorker``'s ``pack``), copied out:
    the buffer is the next mesh's, and the GPU cache keeps some of the arrays."""
    arrays = []
    with mmap.mmap(mesh_fd, sum(sizes), prot=mmap.PROT_READ) as buffer, memoryview(buffer) as v:
        at = 0
        for n in sizes:
            arrays.append(bytearray(v[at : at + n]))
            at += n
    return pickle.loads(rest, buffers=arrays)


def run_job(renderer, key, mesh, table, params) -> tuple:
    if mesh is None and key not in renderer.cache:
        return ("miss", renderer.cache.keys())
    try:
        res = renderer.render(mesh, key, table, params)
    except BaseException as e:  # every failure goes back to the caller
        healthy = recover(renderer)
        return ("error", portable(e), renderer.cache.keys(), healthy)
    return ("ok", res.image, res.timings, res.info, renderer.cache.keys())


def recover(renderer) -> bool:
    """Clear the error flag (reading it does) and check that the context still draws."""
    renderer.ctx.error  # noqa: B018 - glGetError clears the flag it returns
    return probe(renderer)


def probe(renderer) -> bool:
    """Draw a small cube with a one-texel red table: True when it comes out lit red and GL
    reports no error."""
    try:
        from renderer.gl import pipeline
        from renderer.mesh import builtins

        table = np.array([[c / 255 for c in PROBE_COLOR] + [1.0]], dtype=np.float32)
        # The parameter class the pipeline itself draws with, wherever it is defined.
        params = pipeline.RenderParams.from_dict({"size": [PROBE_SIZE, PROBE_SIZE]})
        probe = renderer.render(builtins.cube(), PROBE_KEY, table, params)
    except Exception:  # a probe that cannot render is the answer
        traceback.print_exc(file=sys.stderr)
        return False
    rgb = probe.image[..., :3].reshape(-1, 3).astype(int)
    lit = (np.abs(rgb - PROBE_COLOR).max(axis=1) <= 8).any()
    return bool(lit) and renderer.ctx.error == "GL_NO_ERROR"


def portable(e: BaseException) -> BaseException:
    """``e`` if it is a domain error that survives pickling, else its text in a
    ``RenderFailedError`` (a bug: logged here with its traceback, which does not travel)."""
    if isinstance(e, ShadeTableError):
        with contextlib.suppress(Exception):
            pickle.loads(pickle.dumps(e))
            return e
    traceback.print_exception(e, file=sys.stderr)
    return RenderFailedError(f"{type(e).__name__}: {e}")
