"""Camera and light maths for a render: view and projection matrices, auto-framing. Pure numpy.

The parameters themselves (``RenderParams``, ``Camera``, ``Light``...) are declared and validated
in ``renderer.render.params``; this module turns them into the matrices the GL side needs, so
that the framing can be tested without a GPU.

Conventions: right-handed, column vectors, OpenGL clip space (NDC z in [-1, 1]). View space
looks down -z with +y up and +x right. ``up="z"`` (CAD, STL) is handled by rotating world +z
onto the canonical +y before the orbit, so yaw and pitch mean the same thing for both.
"""

import math
from dataclasses import dataclass

import numpy as np

from renderer.render.params import Camera, Light, RenderParams

# The bounding sphere fills the shorter side of the frame less this margin, so that silhouette
# lines a few pixels wide stay inside the picture.
FRAME_MARGIN = 1.06


def rotation(camera: Camera) -> np.ndarray:
    """(3, 3) world -> view rotation (no translation); an unresolved "auto" is y."""
    basis = _UP_BASIS.get(camera.up, _UP_BASIS["y"])
    yaw, pitch = math.radians(camera.yaw), math.radians(camera.pitch)
    # Orbit: the camera sits at yaw about +y, raised by pitch, looking at the centre.
    return _rot_x(pitch) @ _rot_y(-yaw) @ basis


def eye_direction(camera: Camera) -> np.ndarray:
    """Unit vector, world space, from the target towards the camera."""
    return rotation(camera).T @ np.array([0.0, 0.0, 1.0])


def distance(camera: Camera, radius: float, aspect: float, margin: float = FRAME_MARGIN) -> float:
    """Camera distance from the sphere centre that frames the sphere (zoom 1)."""
    radius = max(float(radius), 1e-12)
    if camera.projection == "orthographic":
        return 3.0 * radius
    half_y = math.radians(camera.fov) / 2.0
    half = min(half_y, math.atan(math.tan(half_y) * aspect))
    # The sphere's outline subtends asin(r / d); choose it so that its tangent is the frame's
    # divided by the margin, which fills the frame alike at any field of view.
    cone = math.atan(math.tan(half) / margin)
    return radius / math.sin(cone)


def view_matrix(
    camera: Camera, center, radius: float, aspect: float, margin: float = FRAME_MARGIN
) -> np.ndarray:
    """(4, 4) float64 world -> view."""
    rot = rotation(camera)
    d = distance(camera, radius, aspect, margin)
    m = np.eye(4)
    m[:3, :3] = rot
    # The centre lands at (0, 0, -d) in view space.
    m[:3, 3] = -rot @ np.asarray(center, dtype=np.float64) + np.array([0.0, 0.0, -d])
    return m


def projection_matrix(
    camera: Camera, radius: float, aspect: float, margin: float = FRAME_MARGIN
) -> np.ndarray:
    """(4, 4) float64 view -> clip, with near and far planes hugging the sphere."""
    radius = max(float(radius), 1e-12)
    d = distance(camera, radius, aspect, margin)
    near, far = _near_far(d, radius)
    if camera.projection == "orthographic":
        half_h = radius * margin / camera.zoom
        if aspect < 1.0:
            half_h /= aspect
        return _ortho(half_h * aspect, half_h, near, far)
    # Zoom is a lens zoom: it narrows the field of view, so the camera never enters the sphere
    # and the perspective stays that of the framing distance.
    t = math.tan(math.radians(camera.fov) / 2.0) / camera.zoom
    return _perspective(t * aspect, t, near, far)


def light_direction(light: Light, camera: Camera) -> np.ndarray:
    """Unit (3,) direction towards the light, in view space."""
    d = np.asarray(light.direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    return rotation(camera) @ d if light.space == "world" else d


@dataclass(frozen=True)
class Frame:
    """The matrices of one render: everything the GL side needs from the camera and light."""

    view: np.ndarray  # (4, 4) float32 world -> view
    projection: np.ndarray  # (4, 4) float32 view -> clip
    light_dir: np.ndarray  # (3,) float32, view space, unit
    orthographic: bool
    radius: float
    distance: float

    @property
    def outside(self) -> bool:
        """The near plane (so the camera too) is outside the bounding sphere: nothing of the
        mesh is clipped open, so a closed mesh shows only the faces on its near side
        (``renderer.mesh.edges.closed_side``)."""
        # the sphere's nearest point is at depth distance - radius
        return _near_far(self.distance, self.radius)[0] < self.distance - self.radius


def frame(params: RenderParams, center, radius: float) -> Frame:
    """Camera and light matrices framing a bounding sphere for ``params``."""
    aspect = params.aspect
    cam = params.camera
    radius = float(radius) if radius > 0 and math.isfinite(radius) else 1.0
    margin = frame_margin(params)
    view = view_matrix(cam, center, radius, aspect, margin)
    proj = projection_matrix(cam, radius, aspect, margin)
    return Frame(
        view.astype(np.float32),
        proj.astype(np.float32),
        light_direction(params.light, cam).astype(np.float32),
        cam.projection == "orthographic",
        radius,
        distance(cam, radius, aspect, margin),
    )


def frame_margin(params: RenderParams) -> float:
    """FRAME_MARGIN, or more where the silhouette (drawn outside the outline) would not fit:
    the sphere's radius in pixels plus the line width stays inside the shorter side."""
    half = min(params.size) / 2.0
    line = params.outline.silhouette
    pad = (line.width if line is not None else 0.0) + 1.0
    if half - pad <= half / 4:
        return max(FRAME_MARGIN, 4.0)
    return max(FRAME_MARGIN, half / (half - pad))


def project(frame_: Frame, points, size) -> np.ndarray:
    """World points (n, 3) -> pixel coordinates (n, 2), x right, y down, top-left origin,
    pixel centres at half integers. For tests and overlays."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    clip = (
        np.c_[p, np.ones(len(p))]
        @ (frame_.projection.astype(np.float64) @ frame_.view.astype(np.float64)).T
    )
    ndc = clip[:, :3] / clip[:, 3:4]
    w, h = size
    return np.c_[(ndc[:, 0] + 1) * 0.5 * w, (1 - ndc[:, 1]) * 0.5 * h]


# --- matrices -------------------------------------------------------------------------------

_UP_BASIS = {
    "y": np.eye(3),
    # world (x, y, z) with z up -> canonical (x, z, -y): a front view looks along +y.
    "z": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


# Slack beyond the sphere so that outlines pulled towards the camera are not clipped.
_SLACK = 1.1
# The near plane never comes closer than this fraction of the camera's distance (depth
# precision).
_NEAREST = 1e-3


def _near_far(d: float, radius: float) -> tuple[float, float]:
    return max(d - radius * _SLACK, d * _NEAREST), d + radius * _SLACK


def _perspective(tx: float, ty: float, near: float, far: float) -> np.ndarray:
    m = np.zeros((4, 4))
    m[0, 0] = 1.0 / tx
    m[1, 1] = 1.0 / ty
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def _ortho(half_w: float, half_h: float, near: float, far: float) -> np.ndarray:
    m = np.eye(4)
    m[0, 0] = 1.0 / half_w
    m[1, 1] = 1.0 / half_h
    m[2, 2] = -2.0 / (far - near)
    m[2, 3] = -(far + near) / (far - near)
    return m
