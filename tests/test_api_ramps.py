"""Stateless ramp endpoints through real HTTP: sample, export, import, presets, formats."""

import io

import numpy as np
import pytest
from PIL import Image

TWO_TONE = {
    "name": "Lander two-tone",
    "stops": [{"position": 0.0, "color": "#66667f"}, {"position": 0.375, "color": "#ffffff"}],
    "interpolation": "constant",
    "color_space": "srgb",
    "width": 32,
}
DARK = [0x66 / 255, 0x66 / 255, 0x7F / 255, 1.0]


@pytest.fixture(scope="module")
def client(live_server):
    with live_server.client() as c:
        yield c


def test_sample_two_tone_exact(client):
    r = client.post("api/ramps/sample", json=TWO_TONE)
    assert r.status_code == 200 and r.headers["content-type"] == "application/json"
    body = r.json()
    assert body["width"] == 32 and body["encoding"] == "srgb" and len(body["texels"]) == 32
    t = np.array(body["texels"])
    assert np.allclose(t[:12], DARK, atol=1e-6)
    assert np.allclose(t[12:], 1.0)


def test_sample_options(client):
    r = client.post(
        "api/ramps/sample",
        json={**TWO_TONE, "width": 8, "encoding": "linear", "mapping": "half_lambert"},
    )
    body = r.json()
    assert body["width"] == 8 and body["encoding"] == "linear"
    assert body["mapping"] == "half_lambert"
    assert np.allclose(body["texels"][0][:2], (0.4 / 1.055 + 0.055 / 1.055) ** 2.4, atol=0.01)


@pytest.mark.parametrize(
    "fmt",
    [
        "json",
        "png",
        "png16",
        "bin",
        "npy",
        "shd",
        "ggr",
        "tres",
        "css",
        "glsl",
        "hlsl",
        "h",
        "three",
    ],
)
def test_export_every_format(client, fmt):
    r = client.post(f"api/ramps/export?format={fmt}", json=TWO_TONE)
    assert r.status_code == 200, r.text
    cd = r.headers["content-disposition"]
    assert cd.startswith("attachment;") and 'filename="lander-two-tone.' in cd
    assert len(r.content) > 0


def test_export_png_pixels_and_filename_unicode(client):
    r = client.post("api/ramps/export?format=png", json={**TWO_TONE, "name": "Zwölf Töne"})
    assert r.headers["content-type"] == "image/png"
    assert "filename*=UTF-8''zw%C3%B6lf-t%C3%B6ne.png" in r.headers["content-disposition"]
    px = np.asarray(Image.open(io.BytesIO(r.content)).convert("RGBA"))
    assert px.shape[1] == 32
    assert tuple(px[0, 11]) == (0x66, 0x66, 0x7F, 255) and tuple(px[0, 12]) == (255,) * 4


def test_export_errors(client):
    r = client.post("api/ramps/export?format=bmp", json=TWO_TONE)
    assert r.status_code == 415 and r.json()["error"]["field"] == "format"
    r = client.post("api/ramps/export?format=bin&encoding=weird", json=TWO_TONE)
    assert r.status_code == 422 and r.json()["error"]["field"] == "encoding"


@pytest.mark.parametrize("fmt", ["json", "png", "shd", "ggr", "tres"])
def test_import_round_trip(client, fmt):
    # Grey, so .shd (one grey value per texel) keeps it too.
    grey = {
        **TWO_TONE,
        "stops": [{"position": 0.0, "color": "#666666"}, {"position": 0.375, "color": "#ffffff"}],
    }
    exported = client.post(f"api/ramps/export?format={fmt}", json=grey).content
    r = client.post("api/ramps/import", files={"file": (f"toon.{fmt}", exported)})
    assert r.status_code == 200, r.text
    back = client.post("api/ramps/sample", json=r.json()).json()["texels"]
    want = client.post("api/ramps/sample", json=grey).json()["texels"]
    assert np.allclose(back, want, atol=1 / 255)


def test_import_lander_shd(client, corpus):
    data = (corpus / "lander" / "oneshad.shd").read_bytes()
    r = client.post("api/ramps/import", files={"file": ("oneshad.shd", data)})
    assert r.status_code == 200, r.text
    texels = client.post("api/ramps/sample", json=r.json()).json()["texels"]
    want = [float(x) for x in data.split()]
    assert np.allclose([t[0] for t in texels], want, atol=1 / 255)


def test_import_format_override_and_errors(client):
    data = client.post("api/ramps/export?format=shd", json=TWO_TONE).content
    r = client.post("api/ramps/import?format=shd", files={"file": ("noext", data)})
    assert r.status_code == 200
    r = client.post("api/ramps/import", files={"file": ("noext", data)})
    assert r.status_code == 415 and r.json()["error"]["field"] == "format"
    r = client.post("api/ramps/import", files={"file": ("a.css", b"x")})
    assert r.status_code == 415
    r = client.post("api/ramps/import", files={"file": ("a.shd", b"0.5\nbanana\n")})
    assert r.status_code == 422 and r.json()["error"]["message"]
    r = client.post("api/ramps/import", files={"file": ("a.png", b"\x89PNG garbage")})
    assert r.status_code == 422
    r = client.post("api/ramps/import", files={"file": ("a.json", b"")})
    assert r.status_code == 422 and r.json()["error"]["field"] == "file"


def test_presets_and_formats(client):
    body = client.get("api/presets").json()
    ids = [p["id"] for p in body["presets"]]
    assert len(ids) >= 5
    for p in body["presets"]:
        assert client.post("api/ramps/sample", json=p["ramp"]).status_code == 200
    one = client.get(f"api/presets/{ids[0]}")
    assert one.status_code == 200 and one.json()["stops"]
    assert client.get("api/presets/nope").status_code == 404
    formats = {f["name"]: f for f in client.get("api/formats").json()["formats"]}
    assert formats["png"]["readable"] and not formats["css"]["readable"]
