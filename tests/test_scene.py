"""The camera maths (renderer/render/scene.py, no GL), and the renderer's camera held to the
independent oracle of tests/camera_oracle.py."""

import math

import numpy as np
import pytest

from renderer.render.params import Camera, RenderParams
from renderer.render.scene import eye_direction, frame, project, rotation


def _corners_of_sphere_silhouette(params, center, radius):
    """Project many points of the sphere; return their pixel extent."""
    rng = np.random.default_rng(1)
    v = rng.normal(size=(20000, 3))
    v = v / np.linalg.norm(v, axis=1, keepdims=True) * radius + center
    fr = frame(params, center, radius)
    return project(fr, v, params.size)


@pytest.mark.parametrize("size", [(512, 512), (800, 300), (300, 800)])
@pytest.mark.parametrize("fov", [10, 35, 90])
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_bounding_sphere_fills_the_frame(size, fov, projection):
    params = RenderParams.from_dict(
        {"size": list(size), "camera": {"fov": fov, "projection": projection}}
    )
    center, radius = np.array([3.0, -2.0, 10.0]), 7.5
    px = _corners_of_sphere_silhouette(params, center, radius)
    w, h = size
    assert px[:, 0].min() >= 0 and px[:, 0].max() <= w
    assert px[:, 1].min() >= 0 and px[:, 1].max() <= h
    extent_x = px[:, 0].max() - px[:, 0].min()
    extent_y = px[:, 1].max() - px[:, 1].min()
    # The shorter side is (nearly) filled: within the framing margin plus sampling slack.
    fill = max(extent_x / w, extent_y / h)
    assert 0.9 < fill <= 1.0


def test_zoom_magnifies():
    c, r = np.zeros(3), 1.0
    a = _corners_of_sphere_silhouette(RenderParams.from_dict({}), c, r)
    b = _corners_of_sphere_silhouette(RenderParams.from_dict({"camera": {"zoom": 2}}), c, r)
    ea = a[:, 0].max() - a[:, 0].min()
    eb = b[:, 0].max() - b[:, 0].min()
    assert math.isclose(eb / ea, 2.0, rel_tol=0.01)


def test_orbit_and_up_axis():
    # yaw 0, pitch 0: looking down -z with y up; the eye sits on +z.
    cam = Camera(yaw=0, pitch=0)
    assert np.allclose(eye_direction(cam), [0, 0, 1])
    assert np.allclose(eye_direction(Camera(yaw=90, pitch=0)), [1, 0, 0], atol=1e-12)
    assert np.allclose(eye_direction(Camera(yaw=0, pitch=90)), [0, 1, 0], atol=1e-12)
    # z up: the front view looks along +y from -y, and world +z is screen up.
    zup = Camera(yaw=0, pitch=0, up="z")
    assert np.allclose(eye_direction(zup), [0, -1, 0], atol=1e-12)
    assert np.allclose(rotation(zup) @ [0, 0, 1], [0, 1, 0], atol=1e-12)


def test_world_light_follows_the_camera_rotation():
    p = RenderParams.from_dict(
        {"camera": {"yaw": 90, "pitch": 0}, "light": {"direction": [1, 0, 0], "space": "world"}}
    )
    fr = frame(p, np.zeros(3), 1.0)
    assert np.allclose(fr.light_dir, [0, 0, 1], atol=1e-6)  # light at the eye


def test_project_puts_the_centre_mid_frame():
    p = RenderParams.from_dict({"size": [640, 480]})
    fr = frame(p, np.array([1.0, 2.0, 3.0]), 2.0)
    assert np.allclose(project(fr, [[1.0, 2.0, 3.0]], p.size), [[320, 240]], atol=1e-6)


# --- the renderer's camera against the test oracle (tests/camera_oracle.py) ----------------

ORACLE_CAMERAS = [
    ({}, "obj"),  # the defaults: yaw 30, pitch 20, fov 35, perspective
    ({"camera": {"yaw": -140, "pitch": -35, "fov": 10}}, "obj"),
    ({"camera": {"yaw": 725, "pitch": 90, "fov": 90, "zoom": 3}}, "obj"),
    ({"camera": {"yaw": 45, "pitch": -90, "zoom": 0.5}}, "obj"),
    ({"size": [800, 300], "camera": {"fov": 150, "up": "z"}}, "obj"),
    ({"size": [300, 800], "camera": {"yaw": 200, "pitch": 60}}, "stl"),  # auto: z up
    ({"camera": {"projection": "orthographic", "yaw": 0, "pitch": 0}}, "obj"),
    ({"size": [240, 640], "camera": {"projection": "orthographic", "zoom": 2.5}}, "obj"),
    ({"size": [900, 240], "camera": {"projection": "orthographic", "up": "z"}}, "obj"),
    # a wide silhouette on a small frame widens the margin, a tiny frame quarters the sphere
    ({"size": [64, 48], "outline": {"silhouette": {"width": 9}}}, "obj"),
    ({"size": [16, 16], "outline": {"silhouette": {"width": 8}}}, "obj"),
    ({"light": {"direction": [1, -2, 0.5], "space": "world"}, "camera": {"yaw": 70}}, "obj"),
    ({"light": {"azimuth": 40, "elevation": 30, "space": "world"}, "camera": {"up": "z"}}, "obj"),
]


@pytest.mark.parametrize(("body", "mesh_format"), ORACLE_CAMERAS)
def test_the_renderers_camera_agrees_with_the_oracle(body, mesh_format):
    """scene.frame() and scene.project() put every point where the camera contract says
    (tests/camera_oracle.py, written from the docs): a camera bug fails here, and so cannot
    move a GL test's image and its prediction together."""
    from tests.camera_oracle import camera

    params = RenderParams.from_dict(body)
    resolved = params.model_copy(update={"camera": params.camera.for_mesh(mesh_format)})
    center, radius = np.array([3.0, -2.0, 10.0]), 7.5
    rng = np.random.default_rng(7)
    points = rng.uniform(-1, 1, size=(200, 3)) * radius * 0.57 + center  # inside the sphere
    fr = frame(resolved, center, radius)
    oracle = camera(params, center, radius, mesh_format)
    got = project(fr, points, params.size)
    want = oracle.project(points)
    assert np.abs(got - want).max() < 1e-3  # pixels: the renderer's matrices are float32
    assert np.allclose(fr.light_dir, oracle.light_dir, atol=1e-6)
    assert np.allclose(eye_direction(resolved.camera), (oracle.eye - center) / oracle.distance)
    if not oracle.orthographic:  # (an orthographic camera's distance only moves the depth)
        assert fr.distance == pytest.approx(oracle.distance, rel=1e-9)
    # the points are spread over the sphere's outline, not bunched at its centre
    assert np.ptp(want, axis=0).min() > 0.3 * oracle.outline_radius_px


def test_the_oracle_knows_a_front_view():
    """The oracle itself on a camera that can be worked out by hand: yaw 0, pitch 0, fov 90,
    square, no silhouette. The eye is on +z at d = r / sin(atan(1 / 1.06)); the unit sphere's
    centre is mid-frame, a point at (d tan 45°, 0, 0) level with the eye is at the right edge,
    and +y is up (a smaller pixel y)."""
    from tests.camera_oracle import camera

    params = RenderParams.from_dict(
        {"size": [200, 200], "camera": {"yaw": 0, "pitch": 0, "fov": 90}, "outline": None}
    )
    oracle = camera(params, np.zeros(3), 1.0)
    d = 1.0 / math.sin(math.atan(1 / 1.06))
    assert np.allclose(oracle.eye, [0, 0, d])
    assert np.allclose(
        oracle.project([[0, 0, 0], [d, 0, 0], [0, 0.5, 0]]),
        [[100, 100], [200, 100], [100, 100 - 0.5 / d * 100]],
    )
    # the outline's radius: tan(asin(1 / d)) = tan(45°) / 1.06 of the half frame
    assert oracle.outline_radius_px == pytest.approx(100 / 1.06)
    # yaw 90 puts the eye on +x; up z puts a front view's eye on -y
    assert np.allclose(
        camera(RenderParams.from_dict({"camera": {"yaw": 90, "pitch": 0}}), np.zeros(3), 1.0).eye[
            [1, 2]
        ],
        0,
        atol=1e-12,
    )
    zup = camera(
        RenderParams.from_dict({"camera": {"yaw": 0, "pitch": 0, "up": "z"}}), np.zeros(3), 1.0
    )
    assert zup.eye[1] < 0 and np.allclose(zup.eye[[0, 2]], 0, atol=1e-12)
