"""GPU mesh cache, ramp-only updates, the render worker and the batch renderer."""

import threading

import numpy as np
import pytest

from renderer import builtins
from renderer.ramp import Ramp
from renderer.scene import RenderParams

pytestmark = pytest.mark.gl

A = Ramp.create([(0.0, (0.2, 0.2, 0.3)), (0.375, (1.0, 1.0, 1.0))])
B = Ramp.create([(0.0, (0.5, 0.1, 0.1)), (0.6, (1.0, 0.9, 0.6))], width=64)
SMALL = RenderParams.from_dict({"size": [96, 96]})


def test_ramp_change_rewrites_only_the_table(renderer):
    mesh = builtins.torus()
    key = mesh.content_hash()
    first = renderer.render(mesh, key, A.sample(), SMALL)
    gm, _ = renderer.cache.get(mesh, key)
    vbo, ibo, uploads = gm.buffers["position"].glo, gm.buffers["triangles"].glo, \
        renderer.cache.uploads
    writes = renderer.table_writes
    second = renderer.render(mesh, key, B.sample(), SMALL)
    assert renderer.cache.uploads == uploads, "no re-upload"
    gm2, uploaded = renderer.cache.get(mesh, key)
    assert gm2 is gm and not uploaded
    assert gm2.buffers["position"].glo == vbo and gm2.buffers["triangles"].glo == ibo
    assert renderer.table_writes == writes + 1
    assert second.info["cache_hit"] and second.timings["upload"] == 0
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
    assert set(res.timings) >= {"queue", "upload", "draw", "readback", "total"}
    assert res.timings["total"] >= res.timings["draw"]


def test_worker_ramp_drag_takes_the_gbuffer_fast_path(worker):
    mesh = builtins.torus()
    first = worker.render(mesh, "drag", A.sample(), SMALL).result(timeout=60)
    assert first.info["gbuffer_hit"] is False and first.timings["geometry"] > 0
    res = worker.render(mesh, "drag", B.sample(), SMALL).result(timeout=60)
    assert res.info["gbuffer_hit"] is True
    assert res.timings["geometry"] == 0.0 and res.timings["composite"] > 0.0
    assert set(res.timings) >= {"queue", "upload", "geometry", "composite", "draw", "readback",
                                "total"}
    moved = worker.render(mesh, "drag", B.sample(),
                          RenderParams.from_dict({"size": [96, 96], "camera": {"yaw": 50}}))
    assert moved.result(timeout=60).info["gbuffer_hit"] is False


def test_worker_thread_owns_the_context(worker):
    # Rendering from several threads at once goes through the one GL thread.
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
    from renderer.errors import LimitError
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
    assert rejected is not None and isinstance(rejected, LimitError)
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


def test_batch_renders_files_and_skips_bad_ones(tmp_path, renderer):
    import trimesh

    from renderer.batch import render_files

    good = tmp_path / "box.stl"
    trimesh.creation.box().export(good)
    bad = tmp_path / "broken.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    missing = tmp_path / "missing.ply"
    seen = []
    out = render_files([good, bad, missing], A, {"size": [64, 64]}, tmp_path / "out",
                       progress=lambda i, n, item: seen.append((i, n, item.ok)),
                       renderer=renderer)
    assert [r.ok for r in out] == [True, False, False]
    assert out[0].output == tmp_path / "out" / "box.png" and out[0].output.exists()
    assert out[1].error and out[2].error
    assert seen == [(1, 3, True), (2, 3, False), (3, 3, False)]
