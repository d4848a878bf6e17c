"""The cel pipeline against analytic predictions: bands, colours, shading modes, outlines."""

import numpy as np
import pytest

from renderer.mesh import builtins
from renderer.mesh.edges import edges_of
from renderer.ramp.color import linear_to_srgb, srgb_to_linear
from renderer.ramp.model import Ramp
from renderer.render.params import RenderParams
from renderer.render.scene import frame  # only for Frame.outside: predictions use the oracle
from tests.camera_oracle import camera

pytestmark = pytest.mark.gl

DARK = (0.25, 0.25, 0.35)
LIGHT = (1.0, 1.0, 1.0)
TWO_TONE = Ramp.create([(0.0, DARK), (0.375, LIGHT)])  # texels 0-11 dark, 12-31 light
LIGHT_DIR = [0.3, 0.5, 0.81]
NO_LINES = {"silhouette": None, "crease": None, "material": None}


@pytest.fixture(scope="module")
def fine_sphere():
    return builtins.sphere(256, 128)


def ortho_normals(params: RenderParams, mesh):
    """Per pixel (h, w) of an orthographic render of a sphere: the exact view-space unit normal,
    the distance from the centre in radii, and the camera (``tests.camera_oracle``, not the
    renderer's: its ``view`` and ``light_dir`` are the contract's)."""
    center, radius = mesh.bounding_sphere()
    cam = camera(params, center, radius)
    cx, cy, _ = cam.to_view([center])[0]
    px, py = cam.pixel_rays()
    x, y = (px - cx) / radius, (py - cy) / radius
    rr = x * x + y * y
    z = np.sqrt(np.clip(1 - rr, 0, None))
    return np.stack([x, y, z], -1), np.sqrt(rr), cam


def expected_srgb8(table_rgb, surface_srgb):
    lin = srgb_to_linear(np.asarray(table_rgb)) * srgb_to_linear(np.asarray(surface_srgb))
    return np.round(linear_to_srgb(lin) * 255).astype(int)


def classify(image, colors):
    """Index of the nearest of ``colors`` (k, 3) 0-255 per pixel, and the distance to it."""
    d = np.abs(image[..., None, :3].astype(int) - np.asarray(colors)[None, None]).max(-1)
    return d.argmin(-1), d.min(-1)


def band_params(size=240, shading="pixel", msaa=1):
    return {
        "size": [size, size],
        "camera": {"projection": "orthographic"},
        "light": {"direction": LIGHT_DIR},
        "base_color": "#ffffff",
        "outline": NO_LINES,
        "antialias": msaa,
        "shading": shading,
        "background": "#000000",
    }


def test_ortho_sphere_bands_match_the_analytic_prediction(render, fine_sphere):
    body = band_params()
    res = render(fine_sphere, TWO_TONE, **body)
    n, r, cam = ortho_normals(RenderParams.from_dict(body), fine_sphere)
    u = np.maximum(n @ cam.light_dir, 0)
    predicted = (np.minimum((u * 32).astype(int), 31) >= 12).astype(int)  # 1 = light band
    colors = [expected_srgb8(DARK, (1, 1, 1)), expected_srgb8(LIGHT, (1, 1, 1))]
    got, dist = classify(res.image, colors)
    interior = r < 0.97  # away from the polygonal outline
    assert (dist[interior] <= 1).all(), "interior pixels are exactly one of the two band colours"

    # Away from band edges: every predicted band (at least 99.5%).
    pad = np.pad(predicted, 1, mode="edge")
    h, w = predicted.shape
    neigh = np.stack(
        [pad[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w] for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    )
    edge_zone = neigh.min(0) != neigh.max(0)
    away = interior & ~edge_zone
    assert (got[away] == predicted[away]).mean() >= 0.995
    # Band edges where predicted, to within 1 px: a mismatch always has the rendered band in
    # its predicted 3x3 neighbourhood.
    mismatch = interior & (got != predicted)
    assert ((neigh == got[None]).any(0) | ~mismatch).all()
    assert mismatch.mean() < 0.01
    # Both bands are really there.
    assert 0.2 < predicted[interior].mean() < 0.8


def test_constant_ramp_gives_ramp_times_surface_exactly(render, fine_sphere):
    surface = "#ff8040"
    body = band_params() | {"base_color": surface}
    res = render(fine_sphere, TWO_TONE, **body)
    s = tuple(int(surface[i : i + 2], 16) / 255 for i in (1, 3, 5))
    want = [expected_srgb8(DARK, s), expected_srgb8(LIGHT, s)]
    n, r, cam = ortho_normals(RenderParams.from_dict(body), fine_sphere)
    u = np.maximum(n @ cam.light_dir, 0)
    light = u >= 0.42
    dark = (u <= 0.33) & (r < 0.95)
    img = res.image[..., :3].astype(int)
    assert np.abs(img[light & (r < 0.95)] - want[1]).max() <= 1
    assert np.abs(img[dark] - want[0]).max() <= 1
    assert (res.image[..., 3] == 255).all()


def test_light_colour_and_mtl_colour_modulate(render, fine_sphere):
    body = band_params() | {"light": {"direction": [0, 0, 1], "color": "#808080"}}
    res = render(fine_sphere, Ramp.create([(0.0, LIGHT)]), **body)
    want = expected_srgb8((0.5019608,) * 3, (1, 1, 1))
    c = res.image[120, 120, :3].astype(int)
    assert np.abs(c - want).max() <= 1


def test_vertex_shading_interpolates_u_and_differs_from_pixel_shading(render):
    coarse = builtins.sphere(12, 6)
    pixel = render(coarse, TWO_TONE, **band_params(shading="pixel"))
    vertex = render(coarse, TWO_TONE, **band_params(shading="vertex"))
    colors = [expected_srgb8(DARK, (1, 1, 1)), expected_srgb8(LIGHT, (1, 1, 1))]
    gp, _dp = classify(pixel.image, colors)
    gv, _dv = classify(vertex.image, colors)
    obj = pixel.image[..., :3].max(-1) > 0
    assert (obj == (vertex.image[..., :3].max(-1) > 0)).all(), "same geometry, same coverage"
    differ = (gp != gv) & obj
    assert differ.mean() > 0.005, "per-vertex band edges follow the coarse triangles"
    # Per-pixel on a coarse mesh still tracks the analytic bands better than per-vertex.
    n, r, cam = ortho_normals(RenderParams.from_dict(band_params()), coarse)
    u = np.maximum(n @ cam.light_dir, 0)
    predicted = (np.minimum((u * 32).astype(int), 31) >= 12).astype(int)
    inside = r < 0.8
    assert (gp[inside] != predicted[inside]).mean() < (gv[inside] != predicted[inside]).mean()


def test_half_lambert_mapping_moves_the_band_edge(render, fine_sphere):
    body = band_params() | {"mapping": "half_lambert"}
    res = render(fine_sphere, TWO_TONE, **body)
    n, r, cam = ortho_normals(RenderParams.from_dict(body), fine_sphere)
    u = 0.5 * (n @ cam.light_dir) + 0.5
    predicted = (np.minimum((u * 32).astype(int), 31) >= 12).astype(int)
    colors = [expected_srgb8(DARK, (1, 1, 1)), expected_srgb8(LIGHT, (1, 1, 1))]
    got, _ = classify(res.image, colors)
    inside = r < 0.97
    assert (got[inside] == predicted[inside]).mean() > 0.99


def test_back_half_is_the_first_texel(render, fine_sphere):
    """N·L < 0 -> u = 0: the whole unlit half shows texel 0, not the clamp of a negative u."""
    ramp = Ramp.create([(0.0, (1, 0, 0)), (1 / 32, (0, 1, 0))], width=32)
    body = band_params() | {"light": {"direction": [0, 0, -1]}}
    res = render(fine_sphere, ramp, **body)
    _, r, _ = ortho_normals(RenderParams.from_dict(body), fine_sphere)
    inner = res.image[r < 0.95][:, :3]
    assert (inner == [255, 0, 0]).all()


def test_transparent_background_has_alpha_zero(render, fine_sphere):
    res = render(fine_sphere, TWO_TONE, size=[128, 96], background="transparent")
    img = res.image
    assert img.shape == (96, 128, 4)
    assert (img[0, :, 3] == 0).all() and (img[:, 0, 3] == 0).all()
    assert img[48, 64, 3] == 255
    # Edge pixels are partially covered (MSAA) and straight (not premultiplied) alpha.
    partial = (img[..., 3] > 0) & (img[..., 3] < 255)
    assert partial.any()


def test_image_is_top_row_first(render, fine_sphere):
    """Light from above: the top of the sphere is the light band."""
    body = band_params() | {"light": {"direction": [0, 1, 0]}}
    res = render(fine_sphere, TWO_TONE, **body)
    top, bottom = res.image[40, 120, :3], res.image[200, 120, :3]
    assert top.min() > 200 and bottom.max() < 150


def radial_runs(image, center, radius_px, is_line, angles=72):
    """Length in pixels of line crossing the outline along each radial ray (``is_line``: bool
    or coverage in [0, 1] per pixel)."""
    widths = []
    for a in np.linspace(0, 2 * np.pi, angles, endpoint=False):
        ts = np.arange(radius_px * 0.8, radius_px + 6, 0.25)
        xs = (center[0] + ts * np.cos(a)).astype(int)
        ys = (center[1] - ts * np.sin(a)).astype(int)
        widths.append(is_line[ys, xs].sum() * 0.25)
    return np.array(widths)


@pytest.mark.parametrize("width", [1, 2, 4])
@pytest.mark.parametrize("method", ["edges", "hull"])
def test_silhouette_surrounds_the_outline_at_the_requested_width(
    render, fine_sphere, width, method
):
    body = band_params(msaa=4) | {
        "background": "#0000ff",
        "outline": {
            "silhouette": {"width": width, "color": "#ff0000", "method": method},
            "crease": None,
            "material": None,
        },
    }
    res = render(fine_sphere, Ramp.create([(0.0, LIGHT)]), **body)
    # Red line over a white disc and a blue background: blue is 0 only where the line is, so
    # 1 - blue (linear) is the line's coverage of each pixel, anti-aliasing included.
    coverage = 1.0 - srgb_to_linear(res.image[..., 2] / 255.0)
    center, radius = fine_sphere.bounding_sphere()
    cam = camera(RenderParams.from_dict(body), center, radius)
    c = cam.project([center])[0]
    r_px = cam.outline_radius_px
    widths = radial_runs(res.image, c, r_px, coverage)
    assert widths.min() > 0.5 * width, "no gaps around the outline"
    assert np.abs(widths - width).max() <= 1.0, widths
    # The line lies outside the shaded disc: nothing red well inside.
    yy, xx = np.mgrid[0:240, 0:240] + 0.5
    inside = np.hypot(xx - c[0], yy - c[1]) < r_px - 1.5
    assert coverage[inside].max() < 0.05


def test_backface_silhouette_is_present_all_round(render, fine_sphere):
    body = band_params(msaa=1) | {
        "background": "#0000ff",
        "outline": {
            "silhouette": {"width": 2, "color": "#ff0000", "method": "backface"},
            "crease": None,
            "material": None,
        },
    }
    res = render(fine_sphere, Ramp.create([(0.0, LIGHT)]), **body)
    img = res.image[..., :3].astype(int)
    red = (img[..., 0] > 200) & (img[..., 1] < 60)
    center, radius = fine_sphere.bounding_sphere()
    cam = camera(RenderParams.from_dict(body), center, radius)
    c = cam.project([center])[0]
    widths = radial_runs(res.image, c, cam.outline_radius_px, red)
    assert (widths >= 1).all() and widths.max() <= 4


def test_crease_lines_on_cube_edges_not_across_faces(render):
    cube = builtins.cube()
    body = {
        "size": [256, 256],
        "antialias": 1,
        "base_color": "#ffffff",
        "background": "#0000ff",
        "camera": {"yaw": 30, "pitch": 25},
        "light": {"direction": [0, 0, 1]},
        "outline": {
            "silhouette": None,
            "material": None,
            "crease": {"width": 2, "color": "#ff0000", "angle": 40},
        },
    }
    res = render(cube, Ramp.create([(0.0, LIGHT)]), **body)
    img = res.image[..., :3].astype(int)
    red = (img[..., 0] > 200) & (img[..., 1] < 80) & (img[..., 2] < 80)
    params = RenderParams.from_dict(body)
    center, radius = cube.bounding_sphere()
    cam = camera(params, center, radius)
    eye = cam.eye
    # The three faces towards the eye and their edges (a cube corner seen from (+x, +y, +z)).
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    edges = [
        (a, b)
        for a in range(8)
        for b in range(a + 1, 8)
        if np.abs(corners[a] - corners[b]).sum() == 1.0
    ]
    visible = 0
    for a, b in edges:
        mid = (corners[a] + corners[b]) / 2
        # An edge is visible when one of its two faces faces the eye.
        normals = [np.eye(3)[k] * np.sign(mid[k]) for k in range(3) if abs(mid[k]) == 0.5]
        if not any(n @ (eye - mid) > 0 for n in normals):
            continue
        visible += 1
        for t in (0.25, 0.5, 0.75):
            q = corners[a] + t * (corners[b] - corners[a])
            x, y = cam.project([q])[0]
            win = red[int(y) - 1 : int(y) + 2, int(x) - 1 : int(x) + 2]
            assert win.any(), f"no crease line at edge {a}-{b} t={t}"
    assert visible == 9
    # Face interiors (the visible faces' centres and a grid around them) carry no line.
    for k in range(3):
        for s in (-1, 1):
            n = np.eye(3)[k] * s
            c = n * 0.5
            if n @ (eye - c) <= 0:
                continue
            u, v = np.eye(3)[(k + 1) % 3], np.eye(3)[(k + 2) % 3]
            for du in np.linspace(-0.35, 0.35, 5):
                for dv in np.linspace(-0.35, 0.35, 5):
                    x, y = cam.project([c + du * u + dv * v])[0]
                    assert not red[int(y), int(x)], "crease line across a flat face"


def test_crease_threshold_selects_edges(render):
    cube = builtins.cube()
    base = {
        "size": [128, 128],
        "antialias": 1,
        "base_color": "#ffffff",
        "background": "#0000ff",
        "outline": {"silhouette": None, "material": None},
    }
    on = render(
        cube,
        TWO_TONE,
        **base | {"outline": base["outline"] | {"crease": {"color": "#ff0000", "angle": 89}}},
    )
    off = render(
        cube,
        TWO_TONE,
        **base | {"outline": base["outline"] | {"crease": {"color": "#ff0000", "angle": 91}}},
    )

    def n_red(img):
        return int(((img[..., 0] > 200) & (img[..., 1] < 80)).sum())

    assert n_red(on.image) > 100 and n_red(off.image) == 0


def test_material_lines_separate_the_two_materials(render):
    mesh = builtins.two_material()
    e = edges_of(mesh)
    assert len(e.material) > 0 and len(e.boundary) == 0
    body = {
        "size": [256, 256],
        "antialias": 1,
        "background": "#ffffff",
        "outline": {
            "silhouette": None,
            "crease": None,
            "material": {"width": 2, "color": "#00ff00"},
        },
    }
    res = render(mesh, Ramp.create([(0.0, LIGHT)]), **body)
    img = res.image[..., :3].astype(int)
    green = (img[..., 1] > 200) & (img[..., 0] < 60) & (img[..., 2] < 60)
    params = RenderParams.from_dict(body)
    cam = camera(params, *mesh.bounding_sphere())
    # The front-facing part of the y = 0 ring: points on the +x and +z faces (yaw 30).
    for q in ([0.5, 0.0, 0.0], [0.5, 0.0, 0.3], [0.0, 0.0, 0.5], [-0.3, 0.0, 0.5]):
        x, y = cam.project([q])[0]
        assert green[int(y) - 1 : int(y) + 2, int(x) - 1 : int(x) + 2].any(), q
    # Above and below the line: the two material colours, not the line.
    x, y = cam.project([[0.0, 0.25, 0.5]])[0]
    upper = img[int(y), int(x)]
    x, y = cam.project([[0.0, -0.25, 0.5]])[0]
    lower = img[int(y), int(x)]
    assert upper[0] > upper[2] and lower[2] > lower[0]
    assert green.sum() < 0.05 * green.size


def test_line_widths_hold_regardless_of_mesh_scale(render):
    from renderer.mesh import Mesh

    small = builtins.sphere(96, 48)
    big = Mesh(
        small.positions * 1000.0,
        small.normals,
        small.uv,
        None,
        small.indices,
        small.face_materials,
        small.materials,
    )
    body = {
        "size": [160, 160],
        "antialias": 1,
        "background": "#0000ff",
        "base_color": "#ffffff",
        "outline": {"silhouette": {"width": 3, "color": "#ff0000"}},
    }
    a = render(small, TWO_TONE, **body).image
    b = render(big, TWO_TONE, **body).image
    assert np.abs(a.astype(int) - b.astype(int)).max() <= 2


@pytest.mark.parametrize("inward", [False, True])
def test_culling_a_closed_mesh_changes_no_pixel(render, inward):
    """A closed mesh seen from outside draws only its near side's faces (back faces, or front
    faces of one wound inwards, are culled): the picture is the one all faces make."""
    from dataclasses import replace

    knot = builtins.knot()
    faces = knot.indices[:, ::-1] if inward else knot.indices
    mesh = replace(knot, indices=np.ascontiguousarray(faces), edges=None)
    edges = edges_of(mesh)
    assert edges.closed_side == (-1 if inward else 1)
    every_face = replace(mesh, edges=replace(edges, closed_side=0))
    params = {"size": [200, 160], "camera": {"yaw": 30, "pitch": 20}}
    assert frame(RenderParams.from_dict(params), *mesh.bounding_sphere()).outside
    culled = render(mesh, TWO_TONE, f"closed-{inward}", **params).image
    drawn = render(every_face, TWO_TONE, f"every-face-{inward}", **params).image
    assert (culled[..., :3] != drawn[..., :3]).any(axis=-1).sum() == 0
    # the inward knot is lit as its outside (two-sided shading), so both look alike
    assert (culled[..., 3] > 0).sum() > 5000


def test_every_camera_the_request_allows_is_outside_the_mesh():
    """Zoom narrows the lens and the framing distance grows with the field of view's
    narrowness, so no allowed camera clips a mesh open (which would make culling wrong)."""
    mesh = builtins.sphere(16, 8)
    for projection in ("perspective", "orthographic"):
        for fov in (1, 35, 150):  # the request's range and its default
            for zoom in (0.05, 1, 50):
                for size in ([64, 256], [256, 64], [8, 8]):
                    cam = {"projection": projection, "fov": fov, "zoom": zoom}
                    params = RenderParams.from_dict({"size": size, "camera": cam})
                    assert frame(params, *mesh.bounding_sphere()).outside, (cam, size)


def test_every_cel_switch_is_an_int_uniform_of_the_cel_shaders():
    """The cel pass's switches are compiled in as constants by name: a renamed uniform would
    otherwise silently stay a uniform (never set, so 0)."""
    from renderer.gl.pipeline import CEL_SWITCHES, _shader_source

    source = _shader_source("cel.vert") + _shader_source("cel.frag")
    for name in CEL_SWITCHES:
        assert f"uniform int {name};" in source, name
