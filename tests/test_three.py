"""three.js for real: the vendored three.js (web/vendor/three, served by the app) in Chromium
loads the ``three`` bundle's ES module, and its MeshToonMaterial shades our sphere band for
band like our own render.

The two renders share everything but the shading code: the same sphere (our built-in mesh's
vertices and normals handed to a BufferGeometry), the same camera (our view and projection
matrices copied into three's camera) and the same light (our view-space direction taken back
to world space for a DirectionalLight). Ours indexes the canonical table at max(N·L, 0); three
indexes the bundle's strip at 0.5·N·L + 0.5 and reads its red channel, so the comparison is of
grey levels along the horizontal line through the sphere's centre.
"""

import base64
import io
import json
import re
import zipfile

import numpy as np
import pytest
from PIL import Image

from renderer.mesh import builtins
from renderer.render.params import RenderParams
from renderer.render.scene import frame
from tests.camera_oracle import camera

pytestmark = [pytest.mark.browser, pytest.mark.gl]

SIZE = (240, 200)
THREE_REVISION = "187"
#: the largest band-edge shift along the line that still counts as "the same band", pixels
EDGE_TOLERANCE_PX = 2
#: 8-bit levels: three's sRGB texture decode and encode against ours
LEVEL_TOLERANCE = 2

ONE_SHADOW = {
    "name": "one shadow",
    "stops": [{"position": 0, "color": "#666666"}, {"position": 0.4375, "color": "#ffffff"}],
    "interpolation": "constant",
    "width": 32,
}
# Edges on texel boundaries of both strips (u 8/32 and 20/32 are u' 20/32 and 26/32), so the
# half-Lambert resampling moves none of them.
THREE_BANDS = {
    "name": "three bands",
    "stops": [
        {"position": 0, "color": "#303030"},
        {"position": 0.25, "color": "#8a8a8a"},
        {"position": 0.625, "color": "#e6e6e6"},
    ],
    "interpolation": "constant",
    "width": 32,
}
LIGHTS = {"default": {}, "side": {"light": {"azimuth": 55, "elevation": 15}}}

PAGE = """<!doctype html><meta charset=utf-8><link rel=icon href="data:,"><title>three</title>
<script type=importmap>{"imports": {"three": "/vendor/three/three.module.js"}}</script>
<canvas id=c></canvas>
<script type=module>
import * as THREE from 'three';
import { loadToonMaterial, matchingLight } from './bundle/STEM.three.js';

window.renderToon = async (spec) => {
  const canvas = document.getElementById('c');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, alpha: true,
                                             preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(spec.size[0], spec.size[1], false);
  renderer.setClearColor(0x000000, 0);
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(spec.positions, 3));
  geometry.setAttribute('normal', new THREE.Float32BufferAttribute(spec.normals, 3));
  geometry.setIndex(spec.indices);
  const scene = new THREE.Scene();
  scene.add(new THREE.Mesh(geometry, await loadToonMaterial({ color: 0xffffff })));
  scene.add(matchingLight(new THREE.Vector3(...spec.light)));
  const camera = new THREE.PerspectiveCamera();
  camera.matrixAutoUpdate = false;
  camera.matrix.fromArray(spec.cameraWorld);
  camera.matrixWorldNeedsUpdate = true;
  camera.projectionMatrix.fromArray(spec.projection);
  camera.projectionMatrixInverse.copy(camera.projectionMatrix).invert();
  renderer.render(scene, camera);
  return canvas.toDataURL('image/png');
};
window.threeRevision = THREE.REVISION;
</script>
"""


@pytest.fixture(scope="module")
def page(chromium, live_server):
    context = chromium.new_context(viewport={"width": 800, "height": 600})
    context.set_default_timeout(30_000)
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: m.type == "error" and errors.append(m.text))
    page.errors = errors  # type: ignore[attr-defined]
    yield page
    context.close()


def test_vendored_three_is_served_by_the_app(render_client):
    module = render_client.get("vendor/three/three.module.js")
    assert module.status_code == 200
    assert module.headers["content-type"].startswith("text/javascript")
    # three.module.js imports the core from beside it; both are vendored.
    assert "from './three.core.js'" in module.text
    core = render_client.get("vendor/three/three.core.js")
    assert core.status_code == 200
    assert f"const REVISION = '{THREE_REVISION}';" in core.text
    assert "MIT License" in render_client.get("vendor/three/LICENSE").text
    # Nothing is loaded from elsewhere: no absolute URL is imported by either file.
    for text in (module.text, core.text):
        assert not re.search(r"""(?:import|from)\s*\(?\s*['"](?:https?:)?//""", text)


def _bundle(render_client, ramp: dict) -> dict[str, bytes]:
    r = render_client.post("api/ramps/export?format=bundle&target=three", json=ramp)
    assert r.status_code == 200, r.text
    z = zipfile.ZipFile(io.BytesIO(r.content))
    return {name: z.read(name) for name in z.namelist()}


def _ours(render_client, ramp: dict, extra: dict) -> np.ndarray:
    body = {
        "mesh": "sphere",
        "ramp": ramp,
        "size": list(SIZE),
        "antialias": "none",
        "outline": False,
        "background": "transparent",
        "camera": {"up": "y"},
        **extra,
    }
    r = render_client.post("api/render", json=body)
    assert r.status_code == 200, r.text
    return np.asarray(Image.open(io.BytesIO(r.content)).convert("RGBA"))


def _three(page, live_server, case: str, files: dict[str, bytes], spec: dict) -> np.ndarray:
    stem = next(n for n in files if n.endswith(".three.js")).removesuffix(".three.js")
    base = f"{live_server.url}__three__/{case}/"

    def serve(route):
        name = route.request.url.removeprefix(base)
        if name == "index.html":
            route.fulfill(content_type="text/html", body=PAGE.replace("STEM", stem))
        elif name.startswith("bundle/") and name[7:] in files:
            kind = "text/javascript" if name.endswith(".js") else "image/png"
            route.fulfill(content_type=kind, body=files[name[7:]])
        else:
            route.fulfill(status=404, body="")

    page.route(f"{base}**", serve)
    page.goto(base + "index.html")
    page.wait_for_function("window.renderToon !== undefined")
    assert page.evaluate("window.threeRevision") == THREE_REVISION
    url = page.evaluate("spec => window.renderToon(spec)", spec)
    assert page.errors == []  # type: ignore[attr-defined]
    data = base64.b64decode(url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))


def _spec(extra: dict) -> tuple[dict, tuple[int, int]]:
    """Our sphere, camera and light for three.js, and the pixel of the sphere's centre."""
    mesh = builtins.sphere()
    params = RenderParams.from_dict({"size": list(SIZE), "camera": {"up": "y"}, **extra})
    center, radius = mesh.bounding_sphere()
    fr = frame(params, center, radius)
    view = fr.view.astype(np.float64)
    world_light = view[:3, :3].T @ fr.light_dir.astype(np.float64)
    spec = {
        "size": list(SIZE),
        "positions": mesh.positions.astype(float).ravel().tolist(),
        "normals": mesh.normals.astype(float).ravel().tolist(),
        "indices": mesh.indices.astype(int).ravel().tolist(),
        "light": world_light.tolist(),
        # three's matrices are column-major arrays: a row-major matrix's transpose, flattened
        "cameraWorld": np.linalg.inv(view).T.ravel().tolist(),
        "projection": fr.projection.astype(np.float64).T.ravel().tolist(),
    }
    # where the centre lands: the oracle's prediction, not our own matrices' (which three takes)
    cx, cy = camera(params, center, radius).project([center])[0]
    return spec, (int(cx), int(cy))


def bands(row: np.ndarray) -> list[tuple[int, int, int]]:
    """A line of RGBA pixels -> (first x, last x, grey level) of each run of one level on the
    sphere (alpha 255); levels within LEVEL_TOLERANCE are one band."""
    out: list[tuple[int, int, int]] = []
    for x, (grey, alpha) in enumerate(zip(row[:, 0].astype(int), row[:, 3], strict=True)):
        if alpha != 255:
            continue
        if out and out[-1][1] == x - 1 and abs(out[-1][2] - grey) <= LEVEL_TOLERANCE:
            out[-1] = (out[-1][0], x, out[-1][2])
        else:
            out.append((x, x, int(grey)))
    return out


@pytest.mark.parametrize("light", sorted(LIGHTS))
@pytest.mark.parametrize("ramp", [ONE_SHADOW, THREE_BANDS], ids=["one-shadow", "three-bands"])
def test_three_bundle_shades_the_sphere_band_for_band(
    render_client, page, live_server, ramp, light
):
    extra = LIGHTS[light]
    spec, (_, cy) = _spec(extra)
    ours = _ours(render_client, ramp, extra)
    theirs = _three(
        page,
        live_server,
        f"{ramp['name'].replace(' ', '-')}-{light}",
        _bundle(render_client, ramp),
        spec,
    )
    assert theirs.shape == ours.shape
    # The same silhouette: the sphere covers the same pixels (one-pixel rim differences aside).
    covered_ours, covered_theirs = ours[..., 3] == 255, theirs[..., 3] == 255
    assert (covered_ours != covered_theirs).sum() <= 0.01 * covered_ours.sum()
    a, b = bands(ours[cy]), bands(theirs[cy])
    levels = [level for _, _, level in a]
    stops = len({c["color"] for c in ramp["stops"]})
    assert len(a) >= min(stops, 2), f"the line crosses too few of our bands: {a}"
    detail = json.dumps({"ours": a, "three": b})
    assert len(b) == len(a), detail
    assert all(abs(p - q) <= LEVEL_TOLERANCE for p, (_, _, q) in zip(levels, b, strict=True)), (
        detail
    )
    for (a0, a1, _), (b0, b1, _) in zip(a, b, strict=True):
        assert abs(a0 - b0) <= EDGE_TOLERANCE_PX and abs(a1 - b1) <= EDGE_TOLERANCE_PX, detail
    # Not only on that line: the whole sphere has the same grey levels, pixel for pixel but
    # for the few on a band edge.
    both = covered_ours & covered_theirs
    off = np.abs(ours[..., 0].astype(int) - theirs[..., 0].astype(int)) > LEVEL_TOLERANCE
    assert (off & both).sum() <= 0.02 * both.sum(), (off & both).sum()
