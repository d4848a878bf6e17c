"""Renders through real HTTP: image bytes, JSON, sheets, turntables, queue limits."""

import base64
import io
import time

import numpy as np
import pytest
from PIL import Image

from tests.conftest import corpus_files, skip_or_fail

BLACK_WHITE = {
    "stops": [{"position": 0, "color": "#000000"}, {"position": 0.5, "color": "#ffffff"}],
    "width": 32,
}
TWO_TONE = {
    "stops": [{"position": 0, "color": "#404060"}, {"position": 0.375, "color": "#ffffff"}],
    "interpolation": "constant",
    "width": 32,
}
NO_AA = {"outline": False, "antialias": "none", "background": "#ff0000"}


def _pixels(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))


def test_render_png_shows_the_bands(render_client):
    r = render_client.post(
        "api/render", json={"mesh": "sphere", "ramp": BLACK_WHITE, "size": [96, 96], **NO_AA}
    )
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "image/png"
    assert float(r.headers["x-render-ms"]) > 0
    px = _pixels(r.content)
    assert px.shape == (96, 96, 4)
    colours = {tuple(c) for c in px.reshape(-1, 4)}
    # Exactly the two bands on the sphere (white material × ramp) and the red background.
    assert colours == {(0, 0, 0, 255), (255, 255, 255, 255), (255, 0, 0, 255)}
    assert px[48, 48, 0] == 255 and px[48, 48, 1] == 255  # the lit centre (light from front)
    assert tuple(px[0, 0]) == (255, 0, 0, 255)


def test_ramp_change_changes_only_colours(render_client):
    base = {"mesh": "torus", "size": [64, 64], **NO_AA}
    a = _pixels(render_client.post("api/render", json={**base, "ramp": BLACK_WHITE}).content)
    inverted = {
        **BLACK_WHITE,
        "stops": [{"position": 0, "color": "#ffffff"}, {"position": 0.5, "color": "#000000"}],
    }
    b = _pixels(render_client.post("api/render", json={**base, "ramp": inverted}).content)
    on_mesh = a[..., 1] == a[..., 0]  # not the red background
    assert on_mesh.any()
    assert np.array_equal(255 - a[on_mesh, :3], b[on_mesh, :3])


@pytest.mark.parametrize(
    "fmt,mime", [("webp", "image/webp"), ("jpeg", "image/jpeg"), ("jpg", "image/jpeg")]
)
def test_formats(render_client, fmt, mime):
    r = render_client.post("api/render", json={"mesh": "cube", "size": [48, 48], "format": fmt})
    assert r.status_code == 200 and r.headers["content-type"] == mime
    assert _pixels(r.content).shape == (48, 48, 4)


def test_json_render_matches_sample(render_client):
    r = render_client.post(
        "api/render",
        json={"mesh": "knot", "ramp": TWO_TONE, "size": [64, 48]},
        headers={"Accept": "application/json"},
    )
    assert r.status_code == 200 and r.headers["content-type"] == "application/json"
    body = r.json()
    sample = render_client.post("api/ramps/sample", json=TWO_TONE).json()
    assert body["ramp"]["texels"] == sample["texels"] and body["ramp"]["width"] == 32
    assert body["mesh"]["triangles"] > 0 and body["size"] == [64, 48]
    timings = body["timings"]
    assert set(timings) == {
        "upload_ms",
        "geometry_ms",
        "composite_ms",
        "readback_ms",
        "render_ms",
        "ipc_ms",
        "queue_ms",
        "total_ms",
        "encode_ms",
        "request_ms",
    }
    assert timings["geometry_ms"] > 0 and timings["composite_ms"] > 0
    # The same names, less the unit, in the standard Server-Timing header.
    phases = dict(p.split(";dur=") for p in r.headers["server-timing"].split(", "))
    assert set(phases) == {k.removesuffix("_ms") for k in timings}
    assert float(phases["total"]) == pytest.approx(timings["total_ms"], abs=0.06)
    assert _pixels(base64.b64decode(body["image"])).shape == (48, 64, 4)


def test_a_colour_only_change_shows_no_geometry_pass(render_client):
    body = {"mesh": "knot", "ramp": TWO_TONE, "size": [64, 48], "background": "#102030"}
    json_ = {"Accept": "application/json"}
    assert render_client.post("api/render", json=body, headers=json_).status_code == 200
    again = render_client.post(
        "api/render",
        json={**body, "background": "#ffffff", "outline": {"silhouette": {"color": "#ff0000"}}},
        headers=json_,
    ).json()["timings"]
    assert again["geometry_ms"] == 0.0 and again["composite_ms"] > 0


def test_ramp_id_and_preset(render_client):
    made = render_client.post("api/ramps", json={**TWO_TONE, "name": "saved"}).json()
    by_id = render_client.post(
        "api/render", json={"mesh": "sphere", "ramp_id": made["id"], "size": [32, 32]}
    )
    inline = render_client.post(
        "api/render", json={"mesh": "sphere", "ramp": TWO_TONE, "size": [32, 32]}
    )
    assert by_id.status_code == 200 and by_id.content == inline.content
    preset = render_client.get("api/presets").json()["presets"][0]["id"]
    assert (
        render_client.post(
            "api/render", json={"mesh": "sphere", "ramp": preset, "size": [32, 32]}
        ).status_code
        == 200
    )
    r = render_client.post("api/render", json={"mesh": "sphere", "ramp_id": "nope"})
    assert r.status_code == 404 and r.json()["error"]["field"] == "ramp_id"
    r = render_client.post(
        "api/render", json={"mesh": "sphere", "ramp": TWO_TONE, "ramp_id": made["id"]}
    )
    assert r.status_code == 422


def test_uploaded_mesh_renders_and_is_reused(render_client):
    # A quad at a depth no other upload has, so its first render is its first GPU upload.
    z = time.time_ns() % 1_000_003 / 1e7
    obj = f"v -1 -1 {z}\nv 1 -1 {z}\nv 1 1 {z}\nv -1 1 {z}\nf 1 2 3\nf 1 3 4\n".encode()
    mesh = render_client.post("api/meshes", files={"file": ("quad.obj", obj)}).json()
    req = {"mesh": mesh["id"], "size": [32, 32], "camera": {"yaw": 0, "pitch": 0}}
    first = render_client.post(
        "api/render", json={**req, "ramp": TWO_TONE}, headers={"Accept": "application/json"}
    ).json()
    second = render_client.post(
        "api/render", json={**req, "ramp": BLACK_WHITE}, headers={"Accept": "application/json"}
    ).json()
    assert first["mesh"]["triangles"] == 2
    # The first render uploads the mesh to the GPU; the second changes only the table and
    # reuses the GPU copy, so it reports no upload at all.
    assert first["timings"]["upload_ms"] > 0
    assert second["timings"]["upload_ms"] == 0


def test_corpus_ok_files_render(render_client, corpus):
    for path in corpus_files(corpus / "ok"):
        mesh = render_client.post(
            "api/meshes", files={"file": (path.name, path.read_bytes())}
        ).json()
        r = render_client.post(
            "api/render",
            json={"mesh": mesh["id"], "ramp": TWO_TONE, "size": [64, 64], "background": "#ff00ff"},
        )
        assert r.status_code == 200, f"{path.name}: {r.text}"
        px = _pixels(r.content)
        assert (px[..., :3] != (255, 0, 255)).any(axis=-1).sum() > 20, path.name


def test_unknown_mesh(render_client):
    r = render_client.post("api/render", json={"mesh": "f" * 32})
    assert r.status_code == 404 and r.json()["error"]["field"] == "mesh"


def test_sheet(render_client):
    r = render_client.post(
        "api/render/sheet",
        json={
            "mesh": "torus",
            "ramps": [TWO_TONE, BLACK_WHITE, "gooch"],
            "views": [{"yaw": 0}, {"yaw": 90, "pitch": 40}],
            "size": [64, 64],
        },
    )
    assert r.status_code == 200, r.text
    px = _pixels(r.content)
    assert px.shape[0] > 3 * 64 and px.shape[1] > 2 * 64
    r = render_client.post(
        "api/render/sheet", json={"mesh": "torus", "ramps": [TWO_TONE], "views": [{"yaw": "left"}]}
    )
    assert r.status_code == 422 and r.json()["error"]["field"] == "views[0].yaw"
    r = render_client.post("api/render/sheet", json={"mesh": "torus", "ramps": [TWO_TONE] * 100})
    assert r.status_code == 413


@pytest.mark.parametrize("fmt", ["webp", "gif"])
def test_turntable(render_client, fmt):
    r = render_client.post(
        "api/render/turntable",
        json={"mesh": "knot", "ramp": TWO_TONE, "frames": 4, "size": [48, 48], "format": fmt},
    )
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == f"image/{fmt}"
    im = Image.open(io.BytesIO(r.content))
    assert im.n_frames == 4
    r = render_client.post("api/render/turntable", json={"mesh": "knot", "frames": 10_000})
    assert r.status_code == 413 and r.json()["error"]["field"] == "frames"
    r = render_client.post("api/render/turntable", json={"mesh": "knot", "format": "png"})
    assert r.status_code == 415


def test_queue_full_is_503_with_retry_after(start_server):
    import concurrent.futures

    import httpx

    server = start_server(max_queue=1)
    if not server.renders:
        skip_or_fail("no renderer")
    req = {"mesh": "knot", "size": [1024, 1024], "antialias": {"msaa": 4, "supersample": 2}}

    def post(_):
        with httpx.Client(base_url=server.url, timeout=120) as c:
            return c.post("api/render", json=req)

    with concurrent.futures.ThreadPoolExecutor(8) as pool:
        responses = list(pool.map(post, range(8)))
    codes = [r.status_code for r in responses]
    assert 200 in codes and 503 in codes, codes
    busy = next(r for r in responses if r.status_code == 503)
    assert busy.headers["retry-after"].isdigit()
    assert busy.json()["error"]["code"] == "queue_full"
