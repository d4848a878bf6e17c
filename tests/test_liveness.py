"""The server stays responsive and its renderer recovers (issue 8, items 1 and 3), through real
HTTP against a real server process whose GL runs in its own render process.

- A render the GPU can't allocate is 413, costs the server and its render process no memory
  to speak of, and the next client's render comes out right.
- ``/api/health`` answers within a second all through a render of several seconds.
- A render past ``SHADE_TABLE_RENDER_TIMEOUT_S`` is stopped at its deadline (503 +
  Retry-After) and the next render succeeds on a fresh render process.
"""

import io
import threading
import time

import httpx
import numpy as np
import pytest
from PIL import Image

from tests.conftest import needs_software_gl, skip_or_fail
from tests.fixtures_server import LiveServer
from tests.procmem import PeakGrowth, children
from tests.slow_mesh import squares_obj

pytestmark = pytest.mark.gl

MiB = 1024 * 1024
SMALL = {"mesh": "cube", "size": [64, 64]}
# 8192² × 4 samples: a 6 GiB G-buffer. The server's budget is raised to let it reach the
# driver (its default refuses it before any work): llvmpipe refuses any texture over 1 GiB.
HUGE = {"mesh": "cube", "size": [4096, 4096], "antialias": {"msaa": 4, "supersample": 2}}
HUGE_BUDGET = {"max_frame_samples": 8192 * 8192 * 4, "max_request_samples": 8192 * 8192 * 4}
SLOW = {"size": [512, 512], "antialias": {"msaa": 4}}
SQUARES = 8000  # at SLOW: 7 s on a quiet 2-core llvmpipe, more on a busy one


def _start(tmp_path_factory, name: str, **settings) -> LiveServer:
    server = LiveServer(tmp_path_factory.mktemp(name), **settings).start()
    if not server.renders:
        server.close()
        skip_or_fail(f"the server has no renderer: {server.health['gl']}")
    return server


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = _start(tmp_path_factory, "liveness", **HUGE_BUDGET)
    yield s
    s.close()


def _render_process(server_pid: int) -> int:
    """The server's main GL child process (the small-frames lane has one of its own)."""
    found = children(server_pid, b"lane=main")
    assert len(found) == 1, f"expected one render process under {server_pid}, found {found}"
    return found[0]


def _pixels(response: httpx.Response) -> np.ndarray:
    assert response.status_code == 200, response.text
    return np.asarray(Image.open(io.BytesIO(response.content)).convert("RGBA"))


def _wait_ready(client: httpx.Client, limit_s: float = 30.0) -> None:
    t0 = time.perf_counter()
    while (r := client.get("api/health/ready")).status_code != 200:
        assert r.status_code == 503 and r.json()["error"]["code"] == "not_ready", r.text
        assert time.perf_counter() - t0 < limit_s, f"not ready after {limit_s:g} s: {r.text}"
        time.sleep(0.1)


def _upload(client: httpx.Client, name: str, data: bytes) -> str:
    r = client.post("api/meshes", files={"file": (name, data)})
    assert r.status_code in (200, 201), r.text
    return r.json()["id"]


def test_a_render_the_gpu_cannot_allocate_is_413_and_the_next_renders(server):
    with server.client() as c:
        needs_software_gl(
            server.health["renderer"], "a GPU with the memory may draw the 6 GiB G-buffer"
        )
        before = _pixels(c.post("api/render", json=SMALL))
        assert (before[..., :3] != 255).any()  # the cube is drawn, not just background
        with PeakGrowth(server.proc.pid) as grew:  # the server and its render process
            t0 = time.perf_counter()
            r = c.post("api/render", json=HUGE)
            elapsed = time.perf_counter() - t0
        assert r.status_code == 413, r.text
        err = r.json()["error"]
        assert err["code"] == "gpu_out_of_memory" and err["field"] == "size"
        assert err["message"].startswith(
            "the GPU could not allocate a 8192×8192×4 render target (6144 MiB)"
        )
        assert elapsed < 5.0
        assert grew.kib < 300 * 1024, f"a process peaked {grew.kib // 1024} MiB above its RSS"
        # The next client gets the same picture as before: nothing of the failure is left.
        assert np.array_equal(_pixels(c.post("api/render", json=SMALL)), before)
        gl = c.get("api/health").json()["gl"]
        assert gl["stats"]["restarts"] == 0  # the context passed its check: no restart


def test_health_answers_within_a_second_throughout_a_long_render(server):
    with server.client() as c:
        mesh_id = _upload(c, "squares.obj", squares_obj(SQUARES))
    latencies: list[float] = []
    failures: list[str] = []
    done = threading.Event()

    def poll():
        with server.client(timeout=5) as hc:
            while not done.is_set():
                t = time.perf_counter()
                try:
                    r = hc.get("api/health")
                    if r.status_code != 200:
                        failures.append(f"health answered {r.status_code}")
                except httpx.HTTPError as e:
                    failures.append(f"health failed: {e!r}")
                latencies.append(time.perf_counter() - t)
                done.wait(0.1)

    poller = threading.Thread(target=poll)
    poller.start()
    try:
        with server.client() as c:
            t0 = time.perf_counter()
            r = c.post("api/render", json={"mesh": mesh_id, **SLOW})
            took = time.perf_counter() - t0
    finally:
        done.set()
        poller.join()
    assert r.status_code == 200, r.text
    assert took > 3.0, f"the render took only {took:.1f} s: not a long render"
    assert not failures, failures
    assert len(latencies) >= 15  # polled all along, every 100 ms
    assert max(latencies) < 1.0, f"slowest health answer {max(latencies):.2f} s"


def test_a_render_past_the_timeout_is_stopped_and_the_next_renders(tmp_path_factory):
    # 2 s: a fresh render process's first render (shaders, the mesh's upload) fits on a busy
    # machine; the slow render needs several times that.
    s = _start(tmp_path_factory, "timeout", render_timeout_s=2)
    try:
        with s.client() as c:
            before = _pixels(c.post("api/render", json=SMALL))
            first_child = _render_process(s.proc.pid)
            mesh_id = _upload(c, "squares.obj", squares_obj(SQUARES))
            t0 = time.perf_counter()
            r = c.post("api/render", json={"mesh": mesh_id, **SLOW})
            elapsed = time.perf_counter() - t0
            assert r.status_code == 503, r.text
            assert r.headers["Retry-After"] == "2"
            err = r.json()["error"]
            assert err["code"] == "render_timeout"
            assert "render timeout of 2 s" in err["message"] or "its 2 s limit" in err["message"]
            assert 1.9 < elapsed < 3.0
            # A client (or a balancer) told Retry-After waits until the node is ready again:
            # a fresh render process, its programs compiled, draws the same picture in time.
            _wait_ready(c)
            assert np.array_equal(_pixels(c.post("api/render", json=SMALL)), before)
            # (the preview was drawn by the small-frames lane: the main one may still be
            # replacing its process)
            deadline = time.monotonic() + 30
            while (stats := c.get("api/health").json()["gl"]["stats"])["restarts"] < 1:
                assert time.monotonic() < deadline, stats
                time.sleep(0.1)
            assert stats["timed_out"] == 1 and stats["restarts"] == 1, stats
            assert 0 < stats["start_ms"] < 10_000
            assert _render_process(s.proc.pid) != first_child
    finally:
        s.close()


def test_the_timeout_is_for_the_whole_turntable_not_each_frame(tmp_path_factory):
    # 120 frames at 720² with MSAA 4 (just inside the sample budget): each is a fraction of a
    # second (none nears the timeout), the whole 5-15 s on llvmpipe; the request's one budget
    # stops it.
    s = _start(tmp_path_factory, "turntable-timeout", render_timeout_s=2)
    try:
        with s.client() as c:
            before = _pixels(c.post("api/render", json=SMALL))
            t0 = time.perf_counter()
            r = c.post(
                "api/render/turntable",
                json={"mesh": "knot", "size": [720, 720], "frames": 120, "antialias": 4},
            )
            elapsed = time.perf_counter() - t0
            assert r.status_code == 503, r.text
            err = r.json()["error"]
            assert err["code"] == "render_timeout" and "of 120 images done" in err["message"]
            assert elapsed < 3.5
            _wait_ready(c)
            assert np.array_equal(_pixels(c.post("api/render", json=SMALL)), before)
    finally:
        s.close()
