"""Face colours on screen: a two-face PLY, red below its diagonal and green above, renders each
face in its own flat colour."""

import numpy as np
import pytest

from renderer.mesh import load
from renderer.ramp.model import Ramp
from tests.test_mesh import TWO_FACE_PLY

pytestmark = pytest.mark.gl

WHITE = Ramp.create([(0.0, (1.0, 1.0, 1.0))])


def test_two_face_ply_renders_each_face_in_its_colour(render):
    mesh = load(TWO_FACE_PLY, "two.ply")
    body = {
        "size": [120, 120],
        "camera": {"projection": "orthographic", "yaw": 0, "pitch": 0, "up": "y"},
        "light": {"direction": [0, 0, 1]},
        "background": "#000000",
        "antialias": 1,
        "outline": {"silhouette": None, "crease": None, "material": None},
    }
    # no base_color: an override colour replaces the mesh's own colours
    image = render(mesh, WHITE, **body).image[..., :3].astype(int)
    # Looking down -z at the unit square: x runs right, y up. (0.75, 0.25) is below the
    # diagonal (the red face), (0.25, 0.75) above it (green); a third of the way from the
    # centre to the frame's edge, far from the diagonal and the square's sides.
    below, above = image[80, 80], image[40, 40]
    assert np.abs(below - [255, 0, 0]).max() <= 1, below
    assert np.abs(above - [0, 255, 0]).max() <= 1, above
    # every lit pixel is one of the two flat colours: no blend across the shared edge
    lit = image.max(axis=2) > 0
    red = (np.abs(image - [255, 0, 0]).max(axis=2) <= 1) & lit
    green = (np.abs(image - [0, 255, 0]).max(axis=2) <= 1) & lit
    assert (red | green)[lit].all()
    assert red.sum() == pytest.approx(green.sum(), rel=0.05)
