"""Every render's cost is known before the work starts: requests over budget are refused at
once (413 naming the limit), the server's memory doesn't move, and the next render works."""

import io
import time

import numpy as np
import pytest
from PIL import Image

from tests.conftest import skip_or_fail
from tests.procmem import PeakGrowth

SMALL = {"mesh": "cube", "size": [64, 64], "outline": False, "antialias": "none"}
#: (request path, body, the limit the message must name)
OVER_BUDGET = [
    (
        "api/render",
        {"mesh": "cube", "size": [4096, 4096], "antialias": {"msaa": 4, "supersample": 2}},
        "max_frame_samples",
    ),
    (
        "api/render",
        {"mesh": "cube", "size": [2048, 2048], "antialias": {"msaa": 16, "supersample": 4}},
        "max_frame_samples",
    ),
    (
        "api/render/sheet",
        {
            "mesh": "cube",
            "size": [4096, 4096],
            "antialias": {"msaa": 1},
            "ramps": ["gooch"] * 8,
            "views": [{"yaw": 10 * i} for i in range(8)],
        },
        "max_request_pixels",
    ),
    (
        "api/render/turntable",
        {"mesh": "cube", "size": [4096, 4096], "antialias": {"msaa": 1}, "frames": 48},
        "max_request_pixels",
    ),
    (
        "api/render/turntable",
        {"mesh": "cube", "size": [512, 512], "frames": 120, "antialias": {"msaa": 16}},
        "max_request_samples",
    ),
]


@pytest.fixture(scope="module")
def server(live_server):
    if not live_server.renders:
        skip_or_fail(f"the server has no renderer: {live_server.health.get('gl')}")
    return live_server


def _pixels(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))


@pytest.mark.parametrize(
    "path, body, limit",
    OVER_BUDGET,
    ids=[f"{p.rsplit('/', 1)[-1]}-{lim}" for p, _, lim in OVER_BUDGET],
)
def test_over_budget_is_refused_before_any_work(server, path, body, limit):
    with server.client() as c:
        before = _pixels(c.post("api/render", json=SMALL).content)
        with PeakGrowth(server.proc.pid) as grew:
            t0 = time.perf_counter()
            r = c.post(path, json=body)
            elapsed = time.perf_counter() - t0
        assert r.status_code == 413, r.text
        err = r.json()["error"]
        assert err["code"] == "too_large" and limit in err["message"]
        assert elapsed < 1.0
        assert grew.kib < 100 * 1024, f"the server peaked {grew.kib // 1024} MiB higher"
        # ... and the next client's render is untouched by it.
        assert np.array_equal(_pixels(c.post("api/render", json=SMALL).content), before)


def test_the_limits_are_in_health(server):
    with server.client() as c:
        limits = c.get("api/health").json()["limits"]
    assert limits["max_frame_samples"] == 4096 * 4096
    assert limits["max_request_pixels"] == 64 * 1024 * 1024
    assert limits["max_request_samples"] == 256 * 1024 * 1024


def test_a_sheet_at_the_limit_still_renders(server):
    # 2 × 2 cells of 64²: well inside every budget, so the budget is not a blanket refusal.
    body = {
        "mesh": "cube",
        "size": [64, 64],
        "ramps": ["gooch", "lander-two-tone"],
        "views": [{"yaw": 0}, {"yaw": 90}],
        "labels": False,
    }
    with server.client() as c:
        r = c.post("api/render/sheet", json=body)
    assert r.status_code == 200, r.text
    assert _pixels(r.content).shape[0] >= 128  # two rows of 64 and the gaps


def test_a_lowered_budget_is_the_servers_own(start_server):
    server = start_server(max_request_pixels=100_000)
    with server.client() as c:
        r = c.post("api/render/turntable", json={"mesh": "cube", "size": [100, 100], "frames": 11})
        assert r.status_code == 413 and "100,000" in r.json()["error"]["message"]
        assert (
            c.post(
                "api/render/turntable", json={"mesh": "cube", "size": [100, 100], "frames": 10}
            ).status_code
            == 200
        )
