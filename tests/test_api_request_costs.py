"""Requests whose cost is in their counts: refused from the counts, in under a second, with
the setting named; ``/api/health`` answers in under a second all the while; the next render is
the same image as before (issue 19: nothing on the event loop grows with the request)."""

import base64
import io
import json
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import numpy as np
import pytest
from PIL import Image

JSON = {"content-type": "application/json"}
SMALL = {"mesh": "cube", "size": [64, 64], "outline": False, "antialias": "none"}
FAST = 1.0  # seconds: a refusal, and any health check meanwhile


class HealthWatch:
    """Polls /api/health from its own thread while a request is in flight; ``worst`` is the
    slowest answer."""

    def __init__(self, url: str):
        self.url, self.times, self._stop = url, [], threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        with httpx.Client(base_url=self.url, timeout=60) as c:
            while not self._stop.is_set():
                t0 = time.perf_counter()
                assert c.get("api/health").status_code == 200
                self.times.append(time.perf_counter() - t0)
                time.sleep(0.02)

    def __enter__(self) -> "HealthWatch":
        self._thread.start()
        time.sleep(0.1)
        return self

    def __exit__(self, *exc) -> None:
        time.sleep(0.1)
        self._stop.set()
        self._thread.join(30)

    @property
    def worst(self) -> float:
        return max(self.times)


@pytest.fixture(scope="module")
def client(live_server):
    with live_server.client() as c:
        yield c


@pytest.fixture(scope="module")
def before(client):
    """An ordinary render before any of it: the next one must match it byte for byte."""
    r = client.post("api/render", json=SMALL)
    assert r.status_code == 200
    return r.content


def _refused(client, live_server, before, send, status, field, words):
    with HealthWatch(live_server.url) as health:
        t0 = time.perf_counter()
        r = send(client)
        seconds = time.perf_counter() - t0
    assert r.status_code == status, r.text[:300]
    err = r.json()["error"]
    assert err["field"] == field and words in err["message"], err
    assert seconds < FAST, f"refused after {seconds:.2f} s"
    assert health.worst < FAST, f"/api/health took {health.worst:.2f} s"
    assert client.post("api/render", json=SMALL).content == before
    return err


def _post(path: str, body: bytes):
    return lambda c: c.post(path, content=body, headers=JSON)


SHEET_20K = json.dumps({"mesh": "cube", "ramps": ["gooch"], "views": [{"yaw": 1}] * 20_000})
SHEET_350K = json.dumps({"mesh": "cube", "ramps": ["gooch"], "views": [{}] * 350_000})


@pytest.mark.parametrize(
    "path,body,field,words",
    [
        # each view was validated (and copied into a full RenderParams) before the count
        ("api/render/sheet", SHEET_20K, "ramps", "(max_sheet_cells)"),
        ("api/render/sheet", SHEET_350K, "ramps", "(max_sheet_cells)"),
        (
            "api/render/sheet",
            json.dumps({"mesh": "cube", "ramps": ["gooch"] * 9, "views": [{"yaw": 1}] * 8}),
            "ramps",
            "72 cells, over this server's limit of 64 (max_sheet_cells)",
        ),
        (
            "api/render/turntable",
            json.dumps({"mesh": "cube", "frames": 121}),
            "frames",
            "(max_frames)",
        ),
        # 64 cells of 1024²: under max_request_pixels, but not with the labels and gaps; it
        # was refused by compose after every cell had rendered (5.8–8.2 s)
        (
            "api/render/sheet",
            json.dumps(
                {
                    "mesh": "cube",
                    "size": [1024, 1024],
                    "ramps": ["gooch"] * 8,
                    "views": [{"yaw": 10 * i} for i in range(8)],
                }
            ),
            "size",
            "(max_request_pixels)",
        ),
        (
            "api/render",
            json.dumps(
                {"mesh": "cube", "material_ramps": {str(i): "gooch" for i in range(50_000)}}
            ),
            "material_ramps",
            "50000 items, over the limit of 64",
        ),
        (
            "api/ramps/sample",
            json.dumps({"stops": [{"position": 0, "color": "#000000"}] * 50_000}),
            "stops",
            "over the limit of 256",
        ),
    ],
)
def test_counts_refused_before_items(client, live_server, before, path, body, field, words):
    _refused(client, live_server, before, _post(path, body.encode()), 413, field, words)


def _fields(n: int) -> bytes:
    part = b'--B\r\nContent-Disposition: form-data; name="f%d"\r\n\r\nx\r\n'
    return b"".join(part % i for i in range(n)) + b"--B--\r\n"


@pytest.mark.parametrize("path", ["api/ramps/import", "api/meshes"])
def test_multipart_fields_capped(client, live_server, before, path):
    body = _fields(100_000)
    headers = {"content-type": "multipart/form-data; boundary=B"}
    err = _refused(
        client,
        live_server,
        before,
        lambda c: c.post(path, content=body, headers=headers),
        400,
        "file",
        "more than 8 fields",
    )
    assert "Maximum" not in err["message"]


@pytest.mark.parametrize("q", ["%00", "a%00", "%E2%80%AE", "%E2%81%A6x", "%E2%80%8F"])
def test_search_refuses_control_characters(client, live_server, before, q):
    client.post("api/ramps", json={"name": "abc", "stops": [{"position": 0, "color": "#000000"}]})
    _refused(
        client,
        live_server,
        before,
        lambda c: c.get(f"api/ramps?q={q}"),
        422,
        "q",
        "control characters",
    )


def test_bidi_controls_leave_file_names(client):
    name = "a\u202egnp.exe\u2066\x00"
    r = client.post("api/ramps/export?format=png", json={"name": name, **_RAMP})
    assert r.status_code == 200
    disposition = r.headers["content-disposition"]
    assert "%E2%80%AE" not in disposition and "%E2%81%A6" not in disposition, disposition
    assert "\u202e" not in disposition


_RAMP = {"stops": [{"position": 0, "color": "#000000"}, {"position": 0.5, "color": "#ffffff"}]}


def _style_image() -> str:
    noise = np.random.default_rng(1).integers(0, 255, (800, 800, 3), dtype=np.uint8)
    buf = io.BytesIO()
    Image.fromarray(noise).save(buf, "PNG")
    assert len(buf.getvalue()) > 1_800_000
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def test_thirty_textured_renders_leave_health_alone(client, live_server, before):
    """30 renders at once, each with a 1.9 MB style image in its body: the bodies are parsed
    and validated off the loop, two at a time; health stays under a second."""
    image = _style_image()

    def one(i: int) -> int:
        style = {"kind": "textured", "image": image, "period": 8 + i % 3}
        body = json.dumps({**SMALL, "style": style}).encode()
        with httpx.Client(base_url=live_server.url, timeout=120) as c:
            return c.post("api/render", content=body, headers=JSON).status_code

    with HealthWatch(live_server.url) as health, ThreadPoolExecutor(30) as pool:
        codes = list(pool.map(one, range(30)))
    assert set(codes) <= {200, 503} and 200 in codes, codes  # 503: the render queue is full
    assert health.worst < FAST, f"/api/health took {health.worst:.2f} s"
    assert client.post("api/render", json=SMALL).content == before
