"""Ramp atlases (issue 11) through real HTTP and the CLI, read back in real GL: each ramp's row
centre holds its table exactly, and a bilinear read there (through the atlas's own GLSL
lookup) equals the nearest read, so no ramp bleeds into another."""

import io
import json
import zipfile

import moderngl
import numpy as np
import pytest
from PIL import Image

from renderer.ramp import presets
from server.cli import main

RAMPS = [
    presets.PRESETS["lander-two-tone"].to_dict(),
    {
        "name": "warm",
        "interpolation": "linear",
        "color_space": "srgb",
        "width": 16,
        "stops": [{"position": 0.0, "color": "#200010"}, {"position": 1.0, "color": "#ffd080"}],
    },
    {
        "name": "cold bands",
        "interpolation": "constant",
        "color_space": "srgb",
        "width": 64,
        "stops": [
            {"position": 0.0, "color": "#001040"},
            {"position": 0.5, "color": "#4080ff"},
            {"position": 0.8, "color": "#e0f0ff"},
        ],
    },
]


@pytest.fixture(scope="module")
def client(live_server):
    with live_server.client() as c:
        yield c


def post_atlas(client, **layout):
    r = client.post("api/ramps/atlas", json={"ramps": RAMPS, **layout})
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/zip"
    z = zipfile.ZipFile(io.BytesIO(r.content))
    assert z.namelist() == ["atlas.png", "atlas.json", "atlas.glsl"]
    png = np.asarray(Image.open(io.BytesIO(z.read("atlas.png"))).convert("RGBA"))
    return png, json.loads(z.read("atlas.json")), z.read("atlas.glsl").decode(), r.content


def tables(client, width: int) -> list[np.ndarray]:
    """Each ramp's table at the atlas width, as /api/ramps/sample gives it, in 8-bit levels."""
    return [
        np.round(
            np.array(client.post("api/ramps/sample", json={**doc, "width": width}).json()["texels"])
            * 255
        ).astype(np.uint8)
        for doc in RAMPS
    ]


@pytest.mark.parametrize("layout", [{}, {"row_height": 3, "padding": 2}])
def test_row_centres_hold_each_table_exactly(client, layout):
    png, index, _, _ = post_atlas(client, **layout)
    rh, pad = layout.get("row_height", 1), layout.get("padding", 1)
    band = rh + 2 * pad
    assert png.shape == (3 * band, 64, 4), "three bands, the widest ramp's width"
    assert index["width"] == 64 and index["height"] == 3 * band
    assert list(index["v"]) == ["Lander two-tone", "warm", "cold bands"]
    for k, (table, entry) in enumerate(zip(tables(client, 64), index["ramps"], strict=True)):
        assert entry["v"] == index["v"][entry["name"]] == (k * band + pad + rh / 2) / (3 * band)
        assert entry["rows"] == [k * band + pad, k * band + pad + rh - 1]
        centre = int(entry["v"] * index["height"])  # the row at (or just below) the centre
        assert np.array_equal(png[centre], table), entry["name"]
        assert (png[k * band : (k + 1) * band] == table).all(), "padding rows repeat the table"


VERTEX = """#version 330
void main() { vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
              gl_Position = vec4(p, 0.0, 1.0); }"""
FRAGMENT = """#version 330
uniform sampler2D atlas;
uniform float dv;  // offset from the row centre, in texels
out vec4 color;
%s
void main() {
    int ramp = int(gl_FragCoord.y);
    float u = gl_FragCoord.x / 4.0 / SHADE_TABLE_ATLAS_WIDTH;  // 4 reads per texel
    if (dv == 0.0) { color = shade_table_atlas(atlas, ramp, u); return; }
    float i = min(floor(u * SHADE_TABLE_ATLAS_WIDTH), SHADE_TABLE_ATLAS_WIDTH - 1.0);
    vec2 size = vec2(textureSize(atlas, 0));
    color = texture(atlas, vec2((i + 0.5) / size.x, SHADE_TABLE_ATLAS_V[ramp] + dv / size.y));
}"""


def gl_reads(gl_ctx, png: np.ndarray, glsl: str, filter_: int, dv: float = 0.0) -> np.ndarray:
    h, w = png.shape[:2]
    tex = gl_ctx.texture((w, h), 4, np.ascontiguousarray(png).tobytes())
    tex.filter = (filter_, filter_)
    tex.repeat_x = tex.repeat_y = False
    prog = gl_ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT % glsl)
    fbo = gl_ctx.simple_framebuffer((4 * w, 3))
    try:
        fbo.use()
        tex.use(0)
        prog["atlas"] = 0
        if "dv" in prog:
            prog["dv"] = dv
        gl_ctx.vertex_array(prog, []).render(moderngl.TRIANGLES, vertices=3)
        return np.frombuffer(fbo.read(components=4), np.uint8).reshape(3, 4 * w, 4)
    finally:
        # Unbind before releasing: moderngl re-binds the framebuffer it thinks is current when
        # it makes the next one, and a released one fails (GL_INVALID_OPERATION) for whoever
        # uses this shared context next.
        gl_ctx.detect_framebuffer(0).use()
        fbo.release()
        prog.release()
        tex.release()


def test_bilinear_read_at_row_centres_equals_nearest(client, gl_ctx):
    png, _, glsl, _ = post_atlas(client)
    want = np.stack([np.repeat(t, 4, axis=0) for t in tables(client, 64)])
    nearest = gl_reads(gl_ctx, png, glsl, moderngl.NEAREST)
    linear = gl_reads(gl_ctx, png, glsl, moderngl.LINEAR)
    assert np.array_equal(nearest, want), "the lookup returns texel floor(u·W) of each ramp"
    assert np.array_equal(linear, nearest)
    # Anywhere up to the padding rows' centres (±1 texel with padding 1) the bilinear read
    # still mixes only rows of the same ramp.
    for dv in (-1.0, -0.5, 0.5, 1.0):
        assert np.array_equal(gl_reads(gl_ctx, png, glsl, moderngl.LINEAR, dv), want), dv


def test_without_padding_bilinear_bleeds(client, gl_ctx):
    """The padding is what keeps neighbours out: without it a read half a row off the centre
    mixes two ramps."""
    png, _, glsl, _ = post_atlas(client, padding=0)
    want = np.stack([np.repeat(t, 4, axis=0) for t in tables(client, 64)])
    assert not np.array_equal(gl_reads(gl_ctx, png, glsl, moderngl.LINEAR, 0.5), want)


def test_atlas_errors(client):
    r = client.post("api/ramps/atlas", json={"ramps": []})
    assert r.status_code == 422 and "ramps" in r.json()["error"]["field"]
    r = client.post("api/ramps/atlas", json={"ramps": RAMPS * 20, "row_height": 64, "padding": 16})
    assert r.status_code == 413 and r.json()["error"]["field"] == "row_height"
    bad = {**RAMPS[1], "stops": [{"position": 2, "color": "#000000"}]}
    r = client.post("api/ramps/atlas", json={"ramps": [RAMPS[0], bad]})
    assert r.status_code == 422 and "ramps" in r.json()["error"]["field"]


def test_cli_atlas_equals_the_api(client, tmp_path):
    for k, doc in enumerate(RAMPS):
        (tmp_path / f"r{k}.json").write_text(json.dumps(doc))
    out = tmp_path / "a.zip"
    files = [str(tmp_path / f"r{k}.json") for k in range(3)]
    assert main(["export", *files, "-f", "atlas", "-O", "row_height=2", "-o", str(out)]) == 0
    assert out.read_bytes() == post_atlas(client, row_height=2)[3]


def test_cli_several_ramps_only_for_atlas(capsys, tmp_path):
    assert (
        main(["export", "lander-two-tone", "three-band", "-f", "png", "-o", str(tmp_path / "x")])
        == 2
    )
    assert "several only for -f atlas" in capsys.readouterr().err
