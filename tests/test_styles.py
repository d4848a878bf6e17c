"""Render styles (issue 10): each reads the ramp; cel stays Lander's look, pixel for pixel.

The sphere scenes are orthographic, lit from +x in view space, with a four-band grey ramp, so
u = n.x and band k covers u in [k/4, (k+1)/4): each band is a vertical strip of the disk whose
pixels are found analytically (tests/test_gl_pipeline.ortho_normals).
"""

import numpy as np
import pytest
from scipy import ndimage

from renderer.mesh import builtins
from renderer.ramp.model import Ramp
from renderer.render import styles
from renderer.render.params import ParamsError, RenderParams
from tests.test_gl_pipeline import ortho_normals

pytestmark = pytest.mark.gl

#: band k's grey (sRGB); every band is inked, the darkest most
GREYS = (0.2, 0.4, 0.6, 0.8)
FOUR_GREYS = Ramp.create([(k / 4, (g, g, g)) for k, g in enumerate(GREYS)], "constant")
NO_LINES = {"silhouette": None, "crease": None, "material": None}


@pytest.fixture(scope="module")
def sphere():
    return builtins.sphere(256, 128)


def sphere_body(style, size=320, **extra):
    return {
        "size": [size, size],
        "camera": {"projection": "orthographic"},
        "light": {"direction": [1, 0, 0]},
        "base_color": "#ffffff",
        "outline": NO_LINES,
        "background": "#ffffff",
        "style": style,
    } | extra


def bands(body, mesh, margin_px=2.0):
    """Band index per pixel (-1 outside the disk or within margin_px of a band edge)."""
    n, r, fr = ortho_normals(RenderParams.from_dict(body), mesh)
    u = np.maximum(n @ fr.light_dir.astype(np.float64), 0)
    k = np.minimum((u * 4).astype(int), 3)
    # Distance to the nearest band edge in pixels: u = n.x is linear in screen x.
    radius_px = 1.0 / abs(n[0, 1, 0] - n[0, 0, 0])
    frac = u * 4 - np.floor(u * 4)
    near_edge = np.minimum(frac, 1 - frac) / 4 * radius_px < margin_px
    inside = r < 0.97
    k[~inside | (near_edge & (u > 0))] = -1
    return k


def ink_share(image, ink=(0, 0, 0), paper=(1, 1, 1)):
    """Per pixel, how much of it is ink: 0 paper .. 1 ink, as the sRGB values mix (the styles
    lay ink on in those terms: black on white, it is the pixel's darkness, 1 − its sRGB grey,
    the ramp texel's own measure of ink)."""
    srgb = image[..., :3] / 255.0
    ink_s, paper_s = np.asarray(ink, float), np.asarray(paper, float)
    return ((paper_s - srgb) / (paper_s - ink_s)).mean(-1)


# --- the field -----------------------------------------------------------------------------


def test_style_defaults_to_cel_and_takes_a_kind_name():
    assert RenderParams.from_dict({}).to_dict()["style"] == {"kind": "cel"}
    ht = RenderParams.from_dict({"style": "halftone"}).style
    assert (ht.kind, ht.cell, ht.angle) == ("halftone", 8.0, 45.0)


@pytest.mark.parametrize(
    "style, field, words",
    [
        ({"kind": "watercolour"}, "style", "'watercolour'"),
        ({"kind": "halftone", "cell": 1}, "style.cell", "at least 2"),
        ({"kind": "halftone", "dots": 3}, "style.dots", "unknown field 'dots'"),
        ({"kind": "cel", "cell": 8}, "style.cell", "unknown field 'cell'"),
        ({"cell": 8}, "style", "kind"),
    ],
)
def test_a_bad_style_is_refused_naming_its_field(style, field, words):
    with pytest.raises(ParamsError) as e:
        RenderParams.from_dict({"style": style})
    assert e.value.field == field
    assert words in e.value.message


def test_style_options_are_composite_only():
    a = RenderParams.from_dict({"style": "halftone"})
    b = RenderParams.from_dict({"style": {"kind": "halftone", "cell": 12, "ink": "#203040"}})
    assert a.geometry_key() == b.geometry_key() == RenderParams.from_dict({}).geometry_key()


def test_cel_style_is_todays_render_byte_for_byte(render, renderer, sphere):
    body = sphere_body({"kind": "cel"})
    without = {k: v for k, v in body.items() if k != "style"}
    assert np.array_equal(
        render(sphere, FOUR_GREYS, **body).image, render(sphere, FOUR_GREYS, **without).image
    )


def test_changing_the_style_runs_only_the_composite(render, renderer, sphere):
    render(sphere, FOUR_GREYS, key="styles-sphere", **sphere_body("cel"))
    passes = renderer.geometry_passes
    for style in ({"kind": "halftone"}, {"kind": "halftone", "cell": 5, "angle": 0}):
        res = render(None, FOUR_GREYS, key="styles-sphere", **sphere_body(style))
        assert res.info["gbuffer_hit"]
    assert renderer.geometry_passes == passes


# --- halftone ------------------------------------------------------------------------------


def test_halftone_mean_ink_per_band_is_the_ramps_ink(render, sphere):
    body = sphere_body({"kind": "halftone", "cell": 8, "angle": 45})
    res = render(sphere, FOUR_GREYS, **body)
    k = bands(body, sphere)
    ink = ink_share(res.image)
    means = [float(ink[k == b].mean()) for b in range(4)]
    assert means == sorted(means, reverse=True), f"ink falls as N·L rises: {means}"
    for b, g in enumerate(GREYS):
        assert abs(means[b] - (1 - g)) < 0.05, f"band {b}: ink {means[b]:.3f}, ramp {1 - g}"
    # Only ink and paper (and antialiased dot edges): it is a halftone, not a grey.
    solid = (ink[k >= 0] < 0.02) | (ink[k >= 0] > 0.98)
    assert solid.mean() > 0.6


@pytest.mark.parametrize("grey", [0.9, 0.8, 0.7, 0.6])
def test_halftone_dot_area_follows_the_ramp(render, grey):
    # A flat-lit plane (a cube face seen straight on) with a one-colour ramp: every cell is
    # one dot whose area is (1 − grey) of the cell.
    cell = 16
    body = {
        "size": [256, 256],
        "camera": {"projection": "orthographic", "yaw": 0, "pitch": 0, "zoom": 2.5},
        "light": {"direction": [0, 0, 1]},
        "base_color": "#ffffff",
        "outline": NO_LINES,
        "antialias": 1,
        "style": {"kind": "halftone", "cell": cell, "angle": 0},
    }
    res = render(builtins.cube(), Ramp.create([(0.0, (grey,) * 3)]), **body)
    ink = ink_share(res.image[32:-32, 32:-32])
    labels, count = ndimage.label(ink > 0.5)
    areas = ndimage.sum_labels(np.ones_like(ink), labels, range(1, count + 1))
    whole = areas[areas > 0.5 * np.median(areas)]
    assert count >= 25
    assert abs(np.median(whole) / cell**2 - (1 - grey)) < 0.03


def test_halftone_thresholds_make_ink_share_linear():
    t = styles.halftone_thresholds()
    n = 400
    f = (np.arange(n) + 0.5) / n - 0.5
    spot = styles.spot(f[None, :], f[:, None])
    for k in (4, 8, 16, 24, 30):
        assert abs((spot < t[k]).mean() - k / 32) < 0.005


# --- hatching ------------------------------------------------------------------------------


def test_hatching_ink_per_band_is_its_tones_coverage(render, sphere):
    # Five tones: the bands' ink 0.8, 0.6, 0.4, 0.2 pick tones 4, 3, 2 and 1 exactly.
    style = {"kind": "hatching", "tones": 5, "cross_from": 4}
    body = sphere_body(style)
    res = render(sphere, FOUR_GREYS, **body)
    cov = styles.tonal_art_map(RenderParams.from_dict(body).style).coverage
    k = bands(body, sphere)
    ink = ink_share(res.image)
    means = [float(ink[k == b].mean()) for b in range(4)]
    assert means == sorted(means, reverse=True), f"ink falls as N·L rises: {means}"
    for b, g in enumerate(GREYS):
        want = float(cov[round((1 - g) * 5) - 1])
        assert abs(means[b] - want) < 0.05, f"band {b}: ink {means[b]:.3f}, tone {want:.3f}"


def test_hatching_blends_the_two_nearest_tones(render, sphere):
    style = {"kind": "hatching", "tones": 4}
    body = sphere_body(style)
    res = render(sphere, FOUR_GREYS, **body)
    cov = np.r_[0.0, styles.tonal_art_map(RenderParams.from_dict(body).style).coverage]
    k = bands(body, sphere)
    ink = ink_share(res.image)
    for b, g in enumerate(GREYS):
        x = (1 - g) * 4
        want = np.interp(x, np.arange(5), cov)
        assert abs(float(ink[k == b].mean()) - want) < 0.05


def _turned(render, mesh, style, yaw):
    body = {
        "size": [256, 256],
        "camera": {"projection": "orthographic", "yaw": yaw, "pitch": 0},
        "light": {"direction": [0, 0, 1]},
        "base_color": "#ffffff",
        "outline": NO_LINES,
        "style": style,
    }
    return body, render(mesh, Ramp.create([(0.0, (0.45,) * 3)]), **body)


def _stick(render, mesh, style):
    """How well frame A's ink, carried along with the surface, matches frame B's: the
    correlation over the middle of the disk, for two frames 6° apart of a turntable."""
    from renderer.render.scene import frame, project

    body_a, a = _turned(render, mesh, style, 0.0)
    body_b, b = _turned(render, mesh, style, 6.0)
    center, radius = mesh.bounding_sphere()
    n, r, fa = ortho_normals(RenderParams.from_dict(body_a), mesh)
    fb = frame(RenderParams.from_dict(body_b), center, radius)
    view_a = fa.view.astype(np.float64)
    c_view = view_a @ np.r_[center, 1.0]
    inner = r < 0.6
    p_view = c_view[:3] + radius * n[inner]
    world = (np.linalg.inv(view_a) @ np.c_[p_view, np.ones(len(p_view))].T).T[:, :3]
    xy = np.floor(project(fb, world, (256, 256))).astype(int)
    ink_a, ink_b = ink_share(a.image), ink_share(b.image)
    carried = float(np.corrcoef(ink_a[inner], ink_b[xy[:, 1], xy[:, 0]])[0, 1])
    in_place = float(np.corrcoef(ink_a[inner], ink_b[inner])[0, 1])
    return carried, in_place


def test_texture_space_strokes_move_with_the_surface(render, sphere):
    carried, in_place = _stick(render, sphere, {"kind": "hatching", "space": "texture", "scale": 2})
    assert carried > 0.6, f"strokes follow the surface (correlation {carried:.2f})"
    assert carried > in_place + 0.3, (carried, in_place)
    carried, in_place = _stick(render, sphere, {"kind": "hatching", "space": "screen"})
    assert in_place > 0.95, f"screen-space strokes stay put (correlation {in_place:.2f})"


def test_texture_space_on_a_mesh_without_uvs_hatches_in_screen_space(render):
    import dataclasses

    mesh = dataclasses.replace(builtins.sphere(64, 32), uv=None)
    style = {"kind": "hatching", "space": "texture"}
    body = sphere_body(style, size=128)
    got = render(mesh, FOUR_GREYS, **body).image
    want = render(mesh, FOUR_GREYS, **sphere_body(style | {"space": "screen"}, size=128)).image
    assert np.array_equal(got, want)


# --- textured ------------------------------------------------------------------------------


@pytest.mark.parametrize("pattern", ["hatch", "crosshatch", "dots", "paper"])
def test_textured_shows_the_shadow_texture_exactly_where_alpha_is_below_one(
    render, sphere, corpus, pattern
):
    from renderer import formats

    path = corpus / "lander" / "two-column.shd"
    ramp = formats.read(path.read_bytes(), filename=path.name)
    table = ramp.sample()
    assert (table[:, 3] < 1).any() and (table[:, 3] == 1).any()
    body = sphere_body({"kind": "textured", "pattern": pattern}, antialias=1)
    textured = render(sphere, table, **body).image.astype(int)
    cel = render(sphere, table, **sphere_body("cel", antialias=1)).image.astype(int)
    n, r, fr = ortho_normals(RenderParams.from_dict(body), sphere)
    u = np.maximum(n @ fr.light_dir.astype(np.float64), 0)
    texel = np.minimum((u * len(table)).astype(int), len(table) - 1)
    shaded = table[texel, 3] < 1
    # One pixel's slack at the alpha edge (a band edge of the table).
    grown = ndimage.binary_dilation(shaded, iterations=1)
    inner = r < 0.97
    differs = np.abs(textured - cel).max(-1) > 0
    assert not (differs & inner & ~grown).any(), "alpha 1: the cel render, to the bit"
    share = differs[inner & shaded].mean()
    assert share > 0.1, f"alpha < 1: the pattern shows ({share:.0%} of pixels differ)"


# --- textured: an image of your own ----------------------------------------------------------

#: an 8×8 two-level pattern, random so that a flip, a turn or a shift of it would show
PATTERN = np.random.default_rng(7).random((8, 8)) < 0.5  # True: dark


def _data_url(pixels: np.ndarray, kind: str = "PNG") -> str:
    import base64
    import io

    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format=kind)
    media = "image/png" if kind == "PNG" else "image/jpeg"
    return f"data:{media};base64," + base64.b64encode(out.getvalue()).decode()


def _pattern_url(pattern: np.ndarray = PATTERN) -> str:
    return _data_url(np.where(pattern, 0, 255).astype(np.uint8))


def test_textured_image_shows_exactly_that_pattern_where_alpha_is_below_one(render, sphere, corpus):
    from renderer import formats

    path = corpus / "lander" / "two-column.shd"
    table = formats.read(path.read_bytes(), filename=path.name).sample()
    assert set(np.unique(table[:, 3])) == {0.0, 1.0}
    # One image texel an output pixel, unturned: tiles start at the top-left (320 = 40 × 8).
    style = {"kind": "textured", "image": _pattern_url(), "period": 8, "angle": 0}
    body = sphere_body(style, antialias=1)
    textured = render(sphere, table, **body).image.astype(int)
    cel = render(sphere, table, **sphere_body("cel", antialias=1)).image.astype(int)
    n, r, fr = ortho_normals(RenderParams.from_dict(body), sphere)
    u = np.maximum(n @ fr.light_dir.astype(np.float64), 0)
    texel = np.minimum((u * len(table)).astype(int), len(table) - 1)
    shaded = table[texel, 3] < 1
    inner = r < 0.97
    rows, cols = np.indices(shaded.shape)
    dark = PATTERN[rows % 8, cols % 8]
    differs = np.abs(textured - cel).max(-1) > 0
    lit = inner & ~ndimage.binary_dilation(shaded, iterations=1)
    assert lit.sum() > 1000 and not differs[lit].any(), "alpha 1: the cel render, to the bit"
    deep = inner & ndimage.binary_erosion(shaded, iterations=1)
    assert deep.sum() > 1000
    # Alpha 0: the whole ink (black) on the image's dark texels, the cel colour on its light.
    assert np.array_equal(differs[deep], dark[deep])
    assert (textured[deep & dark][:, :3] == 0).all()


def test_textured_image_reads_its_darkness_and_tiles_at_the_angle(render):
    # A flat-lit face with a one-colour ramp of alpha 0: the ink share is the image's darkness.
    grey = np.full((16, 16), 128, np.uint8)
    body = {
        "size": [128, 128],
        "camera": {"projection": "orthographic", "yaw": 0, "pitch": 0, "zoom": 2.5},
        "light": {"direction": [0, 0, 1]},
        "base_color": "#ffffff",
        "outline": NO_LINES,
        "antialias": 1,
        "style": {"kind": "textured", "image": _data_url(grey), "period": 16, "angle": 30},
    }
    res = render(builtins.cube(), Ramp.create([(0.0, (1.0, 1.0, 1.0, 0.0))]), **body)
    ink = ink_share(res.image[32:-32, 32:-32])
    assert abs(float(ink.mean()) - (1 - 128 / 255)) < 0.01
    assert float(ink.std()) < 0.01


def test_changing_only_the_image_runs_only_the_composite(render, renderer, sphere, corpus):
    from renderer import formats

    path = corpus / "lander" / "two-column.shd"
    table = formats.read(path.read_bytes(), filename=path.name).sample()
    first = {"kind": "textured", "image": _pattern_url(), "period": 8}
    a = render(sphere, table, key="styles-image", **sphere_body(first))
    passes = renderer.geometry_passes
    second = first | {"image": _pattern_url(~PATTERN)}
    b = render(None, table, key="styles-image", **sphere_body(second))
    assert b.info["gbuffer_hit"] and renderer.geometry_passes == passes
    assert not np.array_equal(a.image, b.image)
    assert RenderParams.from_dict(sphere_body(first)).geometry_key() == (
        RenderParams.from_dict(sphere_body(second)).geometry_key()
    )


def test_a_jpeg_image_is_read_too():
    from renderer.render import styles as st

    url = _data_url(np.zeros((4, 4, 3), np.uint8), "JPEG")
    style = RenderParams.from_dict({"style": {"kind": "textured", "image": url}}).style
    assert style.image_file().kind == "JPEG" and style.image_file().size == (4, 4)
    assert np.allclose(st.pattern_image(style.image_file()).ink, 1.0, atol=0.02)


def _limit_cases():
    import base64
    import zlib

    from renderer.render.params import MAX_PATTERN_IMAGE_BYTES, MAX_PATTERN_IMAGE_SIDE

    side = MAX_PATTERN_IMAGE_SIDE + 1
    # A 1025×1025 PNG is small compressed; its header alone must refuse it.
    wide = _data_url(np.zeros((side, side), np.uint8))
    heavy = "data:image/png;base64," + "A" * (MAX_PATTERN_IMAGE_BYTES // 3 * 4 + 8)
    good = _pattern_url()
    raw = base64.b64decode(good.partition(",")[2])
    cut = raw[: len(raw) - 20]  # IDAT cut short, IEND gone
    not_png = zlib.compress(b"hello")
    return [
        (wide, 413, f"{side}×{side} pixels, over the limit of 1024×1024"),
        (heavy, 413, "over the limit of 2097152 (2 MiB)"),
        ("data:image/png;base64," + base64.b64encode(cut).decode(), 422, "PNG image"),
        ("data:image/png;base64," + base64.b64encode(not_png).decode(), 422, "not a PNG"),
        ("data:image/png;base64,@@@@", 422, "base64 is malformed"),
        ("data:image/gif;base64,R0lGOD==", 422, "PNG or JPEG"),
        ("https://example.com/paper.png", 422, "data URL"),
    ]


@pytest.mark.parametrize("case", range(7))
def test_a_bad_image_is_refused_naming_style_image(case):
    from renderer.errors import LimitError

    image, status, words = _limit_cases()[case]
    with pytest.raises((ParamsError, LimitError)) as e:
        RenderParams.from_dict({"style": {"kind": "textured", "image": image}})
    assert isinstance(e.value, LimitError) == (status == 413)
    assert e.value.field == "style.image"
    assert words in e.value.message, e.value.message


def test_an_image_over_http_renders_and_a_bad_one_is_refused(render_client):
    base = {"mesh": "sphere", "size": [64, 64], "antialias": "none", "outline": False}
    ramp = {"stops": [{"position": 0, "color": "#ffffff00"}], "width": 2}
    style = {"kind": "textured", "image": _pattern_url(), "period": 8, "angle": 0}
    r = render_client.post("api/render", json=base | {"ramp": ramp, "style": style})
    assert r.status_code == 200, r.text
    inverse = style | {"image": _pattern_url(~PATTERN)}
    r2 = render_client.post("api/render", json=base | {"ramp": ramp, "style": inverse})
    assert r2.status_code == 200 and r2.content != r.content
    for image, status, words in _limit_cases()[:3]:
        r = render_client.post(
            "api/render", json=base | {"style": {"kind": "textured", "image": image}}
        )
        assert r.status_code == status, r.text
        error = r.json()["error"]
        assert error["field"] == "style.image" and words in error["message"]


# --- matcap --------------------------------------------------------------------------------


def _lookup(png: bytes, normals: np.ndarray) -> np.ndarray:
    """The test's own matcap reader, as three.js does it: uv = n.xy / 2 + 1/2, v up, nearest."""
    import io

    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGBA")).astype(int)
    size = img.shape[0]
    uv = normals[..., :2] * 0.5 + 0.5
    col = np.clip((uv[..., 0] * size).astype(int), 0, size - 1)
    row = np.clip(((1 - uv[..., 1]) * size).astype(int), 0, size - 1)
    return img[row, col]


@pytest.mark.parametrize("light", ["1,0,0", "0.3,0.5,0.81", "-1,1,0.5"])
def test_matcap_export_is_the_ramp_at_n_dot_l(light):
    from renderer import formats

    png = formats.write(FOUR_GREYS, "matcap", size="256", light=light)
    # A sphere's normals: points of a 512² ortho disk.
    c = (np.arange(512) + 0.5) / 512 * 2 - 1
    x, y = np.meshgrid(c, -c)
    inside = x * x + y * y < 1
    n = np.stack([x, y, np.sqrt(np.clip(1 - x * x - y * y, 0, None))], -1)[inside]
    got = _lookup(png, n)
    lv = np.array([float(v) for v in light.split(",")])
    u = np.maximum(n @ (lv / np.linalg.norm(lv)), 0)
    want = np.round(FOUR_GREYS.sample()[np.minimum((u * 32).astype(int), 31)] * 255)
    match = (np.abs(got - want).max(-1) <= 1).mean()
    assert match >= 0.98, f"{match:.2%} of the disk"


def test_matcap_export_refuses_a_bad_light_naming_it():
    from renderer import formats
    from renderer.errors import FormatError

    for bad in ("1,0", "0,0,0", "a,b,c"):
        with pytest.raises(FormatError) as e:
            formats.write(FOUR_GREYS, "matcap", light=bad)
        assert e.value.field == "light"


def _band_index(image):
    levels = np.round(np.asarray(GREYS) * 255)
    d = np.abs(image[..., :1].astype(int) - levels[None, None, :])
    return d.argmin(-1)


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_matcap_style_band_edges_match_cel_within_a_pixel(render, sphere, projection):
    body = sphere_body(
        {"kind": "matcap"},
        antialias=1,
        light={"direction": [0.6, 0.5, 0.62]},
        camera={"projection": projection},
    )
    cel = _band_index(render(sphere, FOUR_GREYS, **(body | {"style": "cel"})).image)
    mc = _band_index(render(sphere, FOUR_GREYS, **body).image)
    _, r, _ = ortho_normals(
        RenderParams.from_dict(body | {"camera": {"projection": "orthographic"}}), sphere
    )
    inner = r < 0.95 if projection == "orthographic" else np.ones_like(r, bool)
    lo = ndimage.grey_erosion(cel, size=3)
    hi = ndimage.grey_dilation(cel, size=3)
    off = inner & ((mc < lo) | (mc > hi))
    assert not off.any(), f"{off.sum()} pixels more than 1 px from a cel band edge"
    assert (mc == cel)[inner].mean() > 0.98
