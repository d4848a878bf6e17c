"""Fairness and memory of the render processes (issue 19): a small preview is answered while a
huge render is drawing (the small-frames lane, ``renderer.gl.lanes``), and the render process
gives back what its big frames took (``renderer.gl.child``, ``RenderWorker``'s recycling)."""

import time

import numpy as np
import pytest

from renderer.gl import worker as worker_module
from renderer.mesh import builtins
from renderer.ramp.model import Ramp
from renderer.render.params import RenderParams
from tests.procmem import vm_kib
from tests.slow_mesh import squares_mesh

pytestmark = pytest.mark.gl

TABLE = Ramp.create([(0.0, (0.2, 0.2, 0.3)), (0.375, (1.0, 1.0, 1.0))]).sample()
PREVIEW = RenderParams.from_dict({"size": [128, 128]})
#: 8,000 stacked squares at 1024² with MSAA 4: each shaded in full, far more than 5 s here
HUGE = RenderParams.from_dict({"size": [1024, 1024], "antialias": {"msaa": 4}})
MiB = 1024 * 1024


def _skip_without_gl(e: Exception):
    from tests.conftest import skip_or_fail

    skip_or_fail(f"no GL for the render worker: {e}")


@pytest.fixture(scope="module")
def lanes():
    from renderer.gl.lanes import RenderLanes

    try:
        w = RenderLanes(max_queue=4, timeout=120)
    except RuntimeError as e:
        _skip_without_gl(e)
    yield w
    w.close()


def test_frames_are_laned_by_their_cost():
    from renderer.gl.lanes import is_small

    torus = builtins.torus()
    assert is_small(torus, PREVIEW)
    assert is_small(torus, RenderParams.from_dict({"size": [256, 256]}))  # × MSAA 4
    assert is_small(torus, RenderParams.from_dict({"size": [512, 512], "quality": "draft"}))
    assert not is_small(torus, RenderParams.from_dict({"size": [512, 512]}))
    assert not is_small(builtins.sphere(400, 300), PREVIEW)  # 239k triangles


def test_a_mesh_slow_in_the_small_lane_goes_to_the_main_one(lanes):
    from renderer.gl.lanes import SMALL_SECONDS

    squares = squares_mesh(8000, seed=1)  # 16,000 triangles, each shading the whole frame
    frame = RenderParams.from_dict({"size": [256, 256]})
    small_before = lanes.stats["small_lane"]["rendered"]
    first = lanes.render(squares, "squares", TABLE, frame).result(timeout=120)
    assert lanes.stats["small_lane"]["rendered"] == small_before + 1  # it looked small
    if first.timings.render_ms <= SMALL_SECONDS * 1000:
        pytest.skip(f"{first.timings.render_ms:.0f} ms: overdraw is cheap on this GPU")
    main_before = lanes.stats["rendered"]
    lanes.render(squares, "squares", TABLE, frame).result(timeout=120)
    assert lanes.stats["rendered"] == main_before + 1  # learnt: the main lane drew it
    assert lanes.stats["small_lane"]["rendered"] == small_before + 1


def test_a_preview_is_answered_while_a_huge_render_draws(lanes):
    torus = builtins.torus()
    lanes.render(torus, None, TABLE, PREVIEW).result(timeout=60)  # both lanes warm
    huge = lanes.render(squares_mesh(4000), None, TABLE, HUGE)
    time.sleep(0.5)  # it is drawing
    t0 = time.perf_counter()
    preview = lanes.render(torus, None, TABLE, PREVIEW).result(timeout=30)
    waited = time.perf_counter() - t0
    if huge.done() and "llvmpipe" not in (lanes.info.get("renderer") or ""):
        pytest.skip("this GPU draws the huge render in no time: nothing to overtake")
    assert not huge.done(), "the huge render was not huge enough to prove anything"
    assert waited < 5.0, f"the preview waited {waited:.1f} s behind the huge render"
    assert preview.image.shape == (128, 128, 4) and (preview.image[..., 3] > 0).any()
    lanes.stop(huge)  # nobody waits for it: its process is killed and replaced
    with pytest.raises(worker_module.RenderTimeoutError):
        huge.result(timeout=30)
    assert lanes.stats["small_lane"]["rendered"] >= 2


def test_three_4096_renders_give_their_memory_back():
    try:
        w = worker_module.RenderWorker(max_queue=2, timeout=300)
    except RuntimeError as e:
        _skip_without_gl(e)
    try:
        cube = builtins.cube()
        w.render(cube, None, TABLE, PREVIEW).result(timeout=60)
        pid, start = w.pid, vm_kib(w.pid, "VmRSS") * 1024
        big = RenderParams.from_dict({"size": [4096, 4096]})  # MSAA 4: a 1.6 GB G-buffer
        for i in range(3):
            res = w.render(cube, None, TABLE, big).result(timeout=300)
            assert res.image.shape == (4096, 4096, 4)
            grown = vm_kib(w.pid, "VmRSS") * 1024 - start
            kept = f"render {i + 1}: the render process kept {grown / MiB:.0f} MiB"
            assert grown < 600 * MiB, kept
        # given back by freeing the frames, not by replacing the process
        assert w.pid == pid and w.stats["recycled"] == 0
    finally:
        w.close()


def test_a_big_image_leaves_no_pages_behind_in_the_server():
    import os

    try:
        w = worker_module.RenderWorker(max_queue=2, timeout=120)
    except RuntimeError as e:
        _skip_without_gl(e)
    try:
        frame = RenderParams.from_dict({"size": [2048, 2048], "antialias": "none"})
        before = vm_kib(os.getpid(), "RssShmem")
        res = w.render(builtins.cube(), None, TABLE, frame).result(timeout=120)
        assert res.image.shape == (2048, 2048, 4)
        # the 16 MB image crossed in the shared buffer: its pages were handed back
        assert vm_kib(os.getpid(), "RssShmem") - before < 4 * 1024
    finally:
        w.close()


def test_a_bloated_render_process_is_replaced(monkeypatch):
    monkeypatch.setattr(worker_module, "RECYCLE_ABOVE", -(1 << 40))  # any size is too much
    try:
        w = worker_module.RenderWorker(max_queue=2, gpu_cache_bytes=0, timeout=60)
    except RuntimeError as e:
        _skip_without_gl(e)
    try:
        torus = builtins.torus()
        first = w.render(torus, None, TABLE, PREVIEW).result(timeout=60)
        deadline = time.monotonic() + 60
        while w.stats["recycled"] < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert w.stats["recycled"] >= 1
        again = w.render(torus, None, TABLE, PREVIEW).result(timeout=60)
        assert np.array_equal(first.image, again.image)  # the new process draws the same
    finally:
        w.close()
