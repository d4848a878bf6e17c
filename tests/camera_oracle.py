"""An independent camera for pixel predictions: where a world point lands in the image, from the
camera contract alone (docs/DESIGN.md "Camera", docs/RENDERING.md "Camera"), never from
``renderer.render.scene``.

A test that predicts pixels with the renderer's own ``scene.frame()`` moves its prediction with
the image when the camera maths is wrong, and passes. This one is built another way: an eye
placed on the orbit, a look-at basis, a pinhole or parallel projection, each written from the
contract's words:

- up ``z`` (CAD, STL; ``auto`` for STL) is turned onto +y first, so that a front view of a Z-up
  model looks along +y; then yaw and pitch mean the same for both;
- the camera orbits the bounding sphere's centre: ``yaw`` degrees about the up axis, positive
  towards +x (yaw 0 sits on +z), raised ``pitch`` degrees above the horizon, looking at the
  centre with the up axis up;
- perspective: the sphere's outline subtends ``atan(tan(half_fov_min) / margin)``, where
  half_fov_min is the half field of view of the frame's shorter side (``fov`` is vertical);
  orthographic: the shorter side's half extent is ``radius × margin``;
- ``zoom`` is a lens zoom: it divides the field (or the extent), the camera stays where it is;
- ``margin`` is 1.06, or more where the silhouette would not fit: the sphere's radius in pixels
  plus the line's width and a pixel stays inside the shorter side's half;
- a light in ``view`` space is given in view coordinates (x right, y up, z towards the viewer);
  one in ``world`` space turns with the mesh;
- pixels: x right, y down, origin top-left, pixel centres at half integers.

``tests/test_scene.py`` holds the renderer's camera to this one on a spread of cameras.
"""

import math
from dataclasses import dataclass

import numpy as np

from renderer.render.params import RenderParams

MARGIN = 1.06  # the documented framing margin (docs/RENDERING.md)
Z_UP_FORMATS = {"stl"}  # up "auto" is z for these (docs/DESIGN.md: z for STL, y for the rest)


@dataclass(frozen=True)
class OracleCamera:
    """One render's camera: world -> view -> pixels."""

    view: np.ndarray  # (4, 4) float64, world -> view (x right, y up, looking down -z)
    light_dir: np.ndarray  # (3,) unit, view space, towards the light
    size: tuple[int, int]  # (width, height) in pixels
    orthographic: bool
    half_w: float  # the field's half width: tan(half angle), or world units if orthographic
    half_h: float
    radius: float
    distance: float  # from the eye to the sphere's centre

    def to_view(self, points) -> np.ndarray:
        """World points (n, 3) -> view space (n, 3)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return p @ self.view[:3, :3].T + self.view[:3, 3]

    def project(self, points) -> np.ndarray:
        """World points (n, 3) -> pixel coordinates (n, 2)."""
        v = self.to_view(points)
        depth = np.ones(len(v)) if self.orthographic else -v[:, 2]
        ndc_x = v[:, 0] / depth / self.half_w
        ndc_y = v[:, 1] / depth / self.half_h
        w, h = self.size
        return np.c_[(ndc_x + 1) / 2 * w, (1 - ndc_y) / 2 * h]

    def pixel_rays(self) -> tuple[np.ndarray, np.ndarray]:
        """Orthographic only: the view-space (x, y) of every pixel centre, each (h, w)."""
        assert self.orthographic, "a perspective pixel is a ray, not a point in x and y"
        w, h = self.size
        ndc_x = (np.arange(w) + 0.5) / w * 2 - 1
        ndc_y = 1 - (np.arange(h) + 0.5) / h * 2
        return np.broadcast_arrays(ndc_x[None, :] * self.half_w, ndc_y[:, None] * self.half_h)

    @property
    def eye(self) -> np.ndarray:
        """The camera's position, world space."""
        rot = self.view[:3, :3]
        return -rot.T @ self.view[:3, 3]

    @property
    def outline_radius_px(self) -> float:
        """The bounding sphere's outline, a circle about its centre's pixel: its radius."""
        h = self.size[1]
        if self.orthographic:
            return self.radius / self.half_h * h / 2
        return math.tan(math.asin(self.radius / self.distance)) / self.half_h * h / 2


def margin_for(size: tuple[int, int], silhouette_width: float | None) -> float:
    """The framing margin: 1.06, or enough that the outline's radius in pixels plus the
    silhouette's width and a pixel fit in the shorter side's half."""
    half = min(size) / 2
    pad = (silhouette_width or 0.0) + 1.0
    if half - pad <= half / 4:  # a frame too small for its line: the sphere at a quarter
        return max(MARGIN, 4.0)
    return max(MARGIN, half / (half - pad))


def _canonical(up: str) -> np.ndarray:
    """World -> a frame where the up axis is +y: for z up, z goes to +y and -y to +z (the eye
    of a front view, yaw 0, then sits on world -y and looks along +y)."""
    if up == "z":
        return np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    return np.eye(3)


def camera(params: RenderParams, center, radius: float, mesh_format: str = "obj") -> OracleCamera:
    """The camera of a render of ``params`` of a mesh whose bounding sphere is (center, radius),
    loaded from ``mesh_format`` (which resolves up ``auto``)."""
    cam = params.camera
    up = cam.up if cam.up != "auto" else ("z" if mesh_format.lower() in Z_UP_FORMATS else "y")
    width, height = params.size
    aspect = width / height
    line = params.outline.silhouette
    margin = margin_for(params.size, line.width if line is not None else None)
    center = np.asarray(center, dtype=np.float64)
    radius = float(radius)

    # Distance and field. Perspective: half angles of the vertical and horizontal field; the
    # outline's half angle asin(r / d) has the shorter side's tangent over the margin.
    if cam.projection == "orthographic":
        short = radius * margin / cam.zoom
        half_w, half_h = (short, short / aspect) if aspect < 1 else (short * aspect, short)
        distance = 3.0 * radius  # any distance outside the sphere: depth only
    else:
        tan_y = math.tan(math.radians(cam.fov) / 2)
        tan_short = min(tan_y, tan_y * aspect)
        distance = radius / math.sin(math.atan(tan_short / margin))
        half_h = tan_y / cam.zoom
        half_w = half_h * aspect

    # The eye on the orbit (canonical frame, up +y), then a look-at basis.
    yaw, pitch = math.radians(cam.yaw), math.radians(cam.pitch)
    back = np.array(
        [math.cos(pitch) * math.sin(yaw), math.sin(pitch), math.cos(pitch) * math.cos(yaw)]
    )
    forward = -back
    right = np.cross(forward, [0.0, 1.0, 0.0])
    if np.linalg.norm(right) < 1e-9:  # straight down or up: right is still the orbit's tangent
        right = np.array([math.cos(yaw), 0.0, -math.sin(yaw)])
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    to_canonical = _canonical(up)
    basis = np.stack([right, true_up, back]) @ to_canonical  # rows: view axes in world space
    eye = center + distance * (to_canonical.T @ back)
    view = np.eye(4)
    view[:3, :3] = basis
    view[:3, 3] = -basis @ eye

    light = np.asarray(params.light.direction, dtype=np.float64)
    light = light / np.linalg.norm(light)
    if params.light.space == "world":
        light = basis @ light
    return OracleCamera(
        view=view,
        light_dir=light,
        size=(width, height),
        orthographic=cam.projection == "orthographic",
        half_w=half_w,
        half_h=half_h,
        radius=radius,
        distance=distance,
    )
