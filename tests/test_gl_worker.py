"""GPU mesh cache, ramp-only updates, the render worker (GL in a child process), GL that
recovers from a render the driver can't allocate, and the batch renderer."""

import os
import pickle
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from renderer.mesh import builtins
from renderer.ramp.model import Ramp
from renderer.render.params import RenderParams
from tests.conftest import needs_software_gl
from tests.procmem import reset_peak, vm_kib

pytestmark = pytest.mark.gl

A = Ramp.create([(0.0, (0.2, 0.2, 0.3)), (0.375, (1.0, 1.0, 1.0))])
B = Ramp.create([(0.0, (0.5, 0.1, 0.1)), (0.6, (1.0, 0.9, 0.6))], width=64)
SMALL = RenderParams.from_dict({"size": [96, 96]})


def test_ramp_change_rewrites_only_the_table(renderer):
    mesh = builtins.torus()
    key = mesh.content_hash()
    first = renderer.render(mesh, key, A.sample(), SMALL)
    gm, _ = renderer.cache.get(mesh, key)
    vbo, ibo, uploads = (
        gm.buffers["position"].glo,
        gm.buffers["triangles"].glo,
        renderer.cache.uploads,
    )
    writes = renderer.table_writes
    second = renderer.render(mesh, key, B.sample(), SMALL)
    assert renderer.cache.uploads == uploads, "no re-upload"
    gm2, uploaded = renderer.cache.get(mesh, key)
    assert gm2 is gm and not uploaded
    assert gm2.buffers["position"].glo == vbo and gm2.buffers["triangles"].glo == ibo
    assert renderer.table_writes == writes + 1
    assert second.info["cache_hit"] and second.timings.upload_ms == 0
    assert not np.array_equal(first.image, second.image)
    # The same table again is not even re-written.
    renderer.render(mesh, key, B.sample(), SMALL)
    assert renderer.table_writes == writes + 1


def test_cache_is_bounded_by_bytes(gl_ctx):
    from renderer.gl.cache import MeshCache

    cache = MeshCache(gl_ctx, max_bytes=1)  # keeps only the newest entry
    a, b = builtins.sphere(16, 8), builtins.cube()
    _ea, up = cache.get(a)
    assert up and len(cache) == 1
    cache.get(b)
    assert len(cache) == 1 and cache.evictions == 1 and b.content_hash() in cache
    big = MeshCache(gl_ctx, max_bytes=1 << 30)
    big.get(a)
    big.get(b)
    big.get(a)  # a is now the most recent
    assert len(big) == 2 and big.uploads == 2
    cache.clear()
    big.clear()
    assert gl_ctx.error == "GL_NO_ERROR"


@pytest.fixture(scope="module")
def worker():
    from renderer.gl.worker import RenderWorker

    try:
        w = RenderWorker(max_queue=2)
    except RuntimeError as e:
        from tests.conftest import skip_or_fail

        skip_or_fail(f"no GL for the render worker: {e}")
    yield w
    w.close()


def test_worker_renders_and_reports(worker):
    assert "llvmpipe" in worker.info["renderer"] or worker.info["renderer"]
    assert worker.info["max_samples"] >= 1
    res = worker.render(builtins.cube(), None, A.sample(), SMALL).result(timeout=60)
    assert res.image.shape == (96, 96, 4) and res.image.dtype == np.uint8
    t = res.timings
    assert t.total_ms >= t.render_ms >= t.geometry_ms + t.composite_ms > 0
    assert t.queue_ms >= 0 and t.ipc_ms >= 0 and t.readback_ms > 0


def test_worker_ramp_drag_takes_the_gbuffer_fast_path(worker):
    mesh = builtins.torus()
    first = worker.render(mesh, "drag", A.sample(), SMALL).result(timeout=60)
    assert first.info["gbuffer_hit"] is False and first.timings.geometry_ms > 0
    res = worker.render(mesh, "drag", B.sample(), SMALL).result(timeout=60)
    assert res.info["gbuffer_hit"] is True
    assert res.timings.geometry_ms == 0.0 and res.timings.composite_ms > 0.0
    moved = worker.render(
        mesh, "drag", B.sample(), RenderParams.from_dict({"size": [96, 96], "camera": {"yaw": 50}})
    )
    assert moved.result(timeout=60).info["gbuffer_hit"] is False


def test_worker_serialises_renders_from_many_threads(worker):
    # Rendering from several threads at once goes through the one render process.
    mesh = builtins.sphere(24, 12)
    results, errors = [], []

    def go():
        try:
            while True:
                try:
                    results.append(worker.render(mesh, None, A.sample(), SMALL).result(60))
                    return
                except Exception as e:  # QueueFullError: retry, as the server's client would
                    if type(e).__name__ != "QueueFullError":
                        raise
        except Exception as e:
            errors.append(e)

    threads = [threading.Thread(target=go) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(results) == 4
    assert all(np.array_equal(r.image, results[0].image) for r in results)


def test_full_queue_raises_queue_full(worker):
    from renderer.errors import BusyError
    from renderer.gl.worker import QueueFullError

    big = RenderParams.from_dict({"size": [1024, 1024], "antialias": {"supersample": 2}})
    mesh = builtins.knot()
    futures, rejected = [], None
    for _ in range(8):
        try:
            futures.append(worker.render(mesh, None, A.sample(), big))
        except QueueFullError as e:
            rejected = e
            break
    # Busy (503 + Retry-After), not a limit the caller broke.
    assert rejected is not None and isinstance(rejected, BusyError)
    assert rejected.code == "queue_full"
    for f in futures:
        f.result(timeout=120)


def test_timeout_while_queued(worker):
    from renderer.gl.worker import RenderTimeoutError

    big = RenderParams.from_dict({"size": [1024, 1024], "antialias": {"supersample": 2}})
    slow = worker.render(builtins.knot(), None, A.sample(), big)
    late = worker.render(builtins.cube(), None, A.sample(), SMALL, timeout=0.0)
    slow.result(timeout=120)
    with pytest.raises(RenderTimeoutError):
        late.result(timeout=60)


def test_bad_mesh_fails_the_future_not_the_worker(worker):
    with pytest.raises(Exception):  # noqa: B017 - any error, delivered through the future
        worker.render(object(), "x", A.sample(), SMALL).result(timeout=60)
    assert worker.render(builtins.cube(), None, A.sample(), SMALL).result(60).image.shape[0] == 96


# -- the render process: meshes sent once, deadlines enforced, crashes survived ------------


class _Unpicklable:
    """Stands in for a mesh the worker must not send again."""

    def __reduce__(self):
        raise AssertionError("the worker sent a mesh the render process already holds")


@pytest.fixture
def fresh_worker():
    """A worker of its own, for tests that kill its render process."""
    from renderer.gl.worker import RenderWorker

    try:
        w = RenderWorker(max_queue=4)
    except RuntimeError as e:
        from tests.conftest import skip_or_fail

        skip_or_fail(f"no GL for the render worker: {e}")
    yield w
    w.close()


def test_a_cached_mesh_does_not_cross_the_pipe_again(worker):
    mesh = builtins.torus()
    first = worker.render(mesh, "sent-once", A.sample(), SMALL).result(timeout=60)
    again = worker.render(_Unpicklable(), "sent-once", B.sample(), SMALL).result(timeout=60)
    assert first.info["cache_hit"] is False and again.info["cache_hit"] is True
    assert again.image.shape == (96, 96, 4)
    assert again.timings.upload_ms == 0.0 and again.timings.total_ms > 0


def test_a_big_mesh_crosses_through_the_mesh_buffer_and_draws_as_in_process(worker, renderer):
    from renderer.gl.worker import MESH_BUFFER_ABOVE

    mesh = builtins.sphere(300, 150)  # ~90k triangles: a few MB of arrays
    assert sum(a.nbytes for a in (mesh.positions, mesh.normals, mesh.indices)) > MESH_BUFFER_ABOVE
    assert isinstance(worker._live_child().pack(mesh), tuple)  # ("shared", ...): not inline
    params = RenderParams.from_dict({"size": [128, 128]})
    far = worker.render(mesh, "big-through-buffer", A.sample(), params).result(timeout=60)
    near = renderer.render(mesh, "big-in-process", A.sample(), params)
    assert far.info["cache_hit"] is False
    np.testing.assert_array_equal(far.image, near.image)
    # the buffer's pages went back once the render process had copied the arrays out
    assert os.fstat(worker._child.mesh_fd).st_size == 0
    # and the cached copy stays good while another big mesh passes through the buffer
    worker.render(builtins.sphere(310, 150), "big-2", A.sample(), params).result(timeout=60)
    again = worker.render(mesh, "big-through-buffer", B.sample(), params).result(timeout=60)
    np.testing.assert_array_equal(
        again.image, renderer.render(mesh, "big-in-process", B.sample(), params).image
    )


def test_a_mesh_the_process_lacks_is_sent_after_its_miss(worker):
    worker._child.keys.add("ghost")  # the parent wrongly believes the child holds "ghost"
    res = worker.render(builtins.cube(), "ghost", A.sample(), SMALL).result(timeout=60)
    assert res.info["cache_hit"] is False and res.image.shape == (96, 96, 4)


def test_timeout_kills_the_render_and_queued_jobs_run_on_a_new_process(fresh_worker, renderer):
    from renderer.gl.worker import RenderTimeoutError
    from tests.slow_mesh import squares_mesh

    expected = renderer.render(builtins.cube(), None, A.sample(), SMALL).image
    slow = squares_mesh(4000)  # several seconds of fill at 512² x 4 samples on llvmpipe
    first_pid = fresh_worker.pid
    t0 = time.perf_counter()
    doomed = fresh_worker.render(
        slow, None, A.sample(), RenderParams.from_dict({"size": [512, 512]}), timeout=1.0
    )
    behind = fresh_worker.render(builtins.cube(), None, A.sample(), SMALL, timeout=60)
    with pytest.raises(RenderTimeoutError, match="longer than its 1 s limit"):
        doomed.result(timeout=30)
    assert time.perf_counter() - t0 < 2.5  # stopped at its deadline, not when it finished
    # The job queued behind it was never sent to the killed process: it renders on the new one.
    assert np.array_equal(behind.result(timeout=60).image, expected)
    assert fresh_worker.pid not in (None, first_pid)
    stats = fresh_worker.stats
    assert stats["timed_out"] == 1 and stats["restarts"] == 1 and stats["start_ms"] > 0


def test_stop_gives_up_a_running_job_and_drops_a_queued_one(fresh_worker, renderer):
    from renderer.gl.worker import RenderTimeoutError
    from tests.slow_mesh import squares_mesh

    expected = renderer.render(builtins.cube(), None, A.sample(), SMALL).image
    running = fresh_worker.render(
        squares_mesh(4000), None, A.sample(), RenderParams.from_dict({"size": [512, 512]})
    )
    queued = fresh_worker.render(builtins.cube(), None, A.sample(), SMALL)
    time.sleep(0.5)
    t0 = time.perf_counter()
    fresh_worker.stop(queued)
    fresh_worker.stop(running)
    with pytest.raises(RenderTimeoutError, match="stopped: its request ran out of time"):
        running.result(timeout=30)
    assert time.perf_counter() - t0 < 1.0
    assert queued.cancelled()
    assert np.array_equal(
        fresh_worker.render(builtins.cube(), None, A.sample(), SMALL).result(60).image, expected
    )
    assert fresh_worker.stats["restarts"] == 1


def test_a_killed_render_process_is_replaced(fresh_worker, renderer):
    from renderer.gl.worker import RendererCrashedError
    from tests.slow_mesh import squares_mesh

    expected = renderer.render(builtins.cube(), None, A.sample(), SMALL).image
    # Killed while idle (the OOM killer, say): the next job runs on a new process.
    first = fresh_worker.pid
    os.kill(first, signal.SIGKILL)
    time.sleep(0.2)
    assert np.array_equal(
        fresh_worker.render(builtins.cube(), None, A.sample(), SMALL).result(60).image, expected
    )
    # Killed while drawing: that job fails as "try again" (503), the next one renders.
    slow = fresh_worker.render(
        squares_mesh(4000), None, A.sample(), RenderParams.from_dict({"size": [512, 512]})
    )
    time.sleep(0.5)
    second = fresh_worker.pid
    os.kill(second, signal.SIGKILL)
    with pytest.raises(RendererCrashedError, match="killed by signal 9"):
        slow.result(timeout=30)
    assert np.array_equal(
        fresh_worker.render(builtins.cube(), None, A.sample(), SMALL).result(60).image, expected
    )
    assert fresh_worker.stats["restarts"] == 2
    assert fresh_worker.pid not in (first, second)
    for pid in (first, second):  # reaped, not left as zombies
        assert not Path(f"/proc/{pid}").exists()


# -- GL that recovers --------------------------------------------------------------------

HUGE = {"size": [4096, 4096], "antialias": {"msaa": 4, "supersample": 2}}  # 8192² x 4: 6 GiB


def _needs_llvmpipe(info: str) -> None:
    needs_software_gl(info, "a GPU with the memory may draw the 6 GiB G-buffer")


def test_a_target_the_driver_refuses_leaves_nothing_behind(renderer, gl_ctx):
    from renderer.errors import LimitError
    from renderer.gl.errors import GpuAllocationError

    _needs_llvmpipe(gl_ctx.info["GL_RENDERER"])
    cube = builtins.cube()
    expected = renderer.render(cube, None, A.sample(), SMALL).image
    rss = vm_kib("self", "VmRSS")
    with pytest.raises(GpuAllocationError) as err:
        renderer.render(cube, None, A.sample(), RenderParams.from_dict(HUGE))
    assert isinstance(err.value, LimitError) and err.value.field == "size"
    assert "could not allocate a 8192×8192×4 render target (6144 MiB)" in err.value.message
    assert gl_ctx.error == "GL_NO_ERROR"
    # The largest part is asked for first; once refused, nothing else is allocated.
    assert vm_kib("self", "VmRSS") - rss < 200 * 1024
    assert np.array_equal(renderer.render(cube, None, A.sample(), SMALL).image, expected)


def test_a_target_over_the_driver_limit_is_refused_before_allocating(renderer):
    from renderer.gl.errors import GpuAllocationError

    limit = renderer.gbuffers.max_side
    renderer.gbuffers.max_side = 128  # as a driver with a 128-pixel GL_MAX_TEXTURE_SIZE would
    try:
        with pytest.raises(
            GpuAllocationError,
            match=r"192×192×4 render target .* over this "
            r"GPU's largest render target of 128",
        ):
            renderer.render(
                builtins.cube(),
                None,
                A.sample(),
                RenderParams.from_dict(
                    {"size": [96, 96], "antialias": {"msaa": 4, "supersample": 2}}
                ),
            )
    finally:
        renderer.gbuffers.max_side = limit
    assert renderer.render(builtins.cube(), None, A.sample(), SMALL).image.shape == (96, 96, 4)


def test_worker_refuses_an_unallocatable_render_and_renders_the_next(worker, renderer):
    from renderer.errors import LimitError

    _needs_llvmpipe(worker.info["renderer"])
    expected = renderer.render(builtins.cube(), None, A.sample(), SMALL).image
    pid = worker.pid
    reset_peak(pid)
    rss = vm_kib(pid, "VmRSS")
    with pytest.raises(LimitError, match="could not allocate a 8192×8192×4 render target"):
        worker.render(builtins.cube(), None, A.sample(), RenderParams.from_dict(HUGE)).result(60)
    # The render process never held even part of the 6 GiB, and needed no restart.
    assert vm_kib(pid, "VmHWM") - rss < 200 * 1024
    assert worker.pid == pid
    res = worker.render(builtins.cube(), None, A.sample(), SMALL).result(60)
    assert np.array_equal(res.image, expected)


def test_domain_errors_cross_the_pipe_with_their_field():
    from renderer.gl.errors import GpuAllocationError

    e = pickle.loads(pickle.dumps(GpuAllocationError("too big", "size")))
    assert type(e) is GpuAllocationError and e.field == "size" and e.message == "too big"


def test_batch_renders_files_and_skips_bad_ones(tmp_path, renderer):
    import trimesh

    from renderer.batch import render_files

    good = tmp_path / "box.stl"
    trimesh.creation.box().export(good)
    bad = tmp_path / "broken.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    missing = tmp_path / "missing.ply"
    seen = []
    out = render_files(
        [good, bad, missing],
        A,
        {"size": [64, 64]},
        tmp_path / "out",
        progress=lambda i, n, item: seen.append((i, n, item.ok)),
        renderer=renderer,
    )
    assert [r.ok for r in out] == [True, False, False]
    assert out[0].output == tmp_path / "out" / "box.png" and out[0].output.exists()
    assert out[1].error and out[2].error
    assert seen == [(1, 3, True), (2, 3, False), (3, 3, False)]
