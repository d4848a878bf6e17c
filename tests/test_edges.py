"""Feature edges on welded topology (no GL)."""

import numpy as np
import trimesh

from renderer.mesh.edges import feature_edges


def _split(mesh):
    """Every triangle with its own three vertices (like STL)."""
    v = mesh.vertices[mesh.faces].reshape(-1, 3)
    return v, np.arange(len(v)).reshape(-1, 3)


def test_cube_has_twelve_creases_and_no_boundary():
    box = trimesh.creation.box()
    for positions, faces in [(box.vertices, box.faces), _split(box)]:
        e = feature_edges(positions, faces)
        assert len(e.crease) == 12
        assert np.allclose(e.crease_angles, 90)
        assert len(e.boundary) == 0 and len(e.material) == 0
        assert e.welded_vertices == 8
        assert len(e.adjacency) == 18  # every edge is manifold and consistently wound


def test_split_normals_and_seams_make_no_false_edges():
    s = trimesh.creation.icosphere(3)
    positions, faces = _split(s)
    e = feature_edges(positions, faces)
    assert len(e.boundary) == 0
    assert len(e.creases(40)) == 0
    assert e.welded_vertices == len(s.vertices)


def test_threshold_is_a_prefix():
    box = trimesh.creation.box()
    e = feature_edges(box.vertices, box.faces)
    assert e.crease_count(89.9) == 12 and e.crease_count(90.1) == 0


def test_open_boundary():
    box = trimesh.creation.box()
    keep = box.face_normals[:, 2] < 0.5  # an open box: the top removed
    e = feature_edges(box.vertices, box.faces[keep])
    assert len(e.boundary) == 4
    # Each boundary edge's opposite vertex is on one of its faces.
    assert len(e.boundary_opposite) == len(e.boundary)


def test_material_edges():
    box = trimesh.creation.box()
    fm = (box.face_normals[:, 2] > 0.5).astype(int)  # top face vs the rest
    e = feature_edges(box.vertices, box.faces, fm)
    # The +z face (two triangles) borders four side faces.
    assert len(e.material) == 4


def test_inconsistent_winding_is_not_a_crease():
    box = trimesh.creation.icosphere(2)
    faces = box.faces.copy()
    faces[::7] = faces[::7, ::-1]
    e = feature_edges(box.vertices, faces)
    assert len(e.creases(40)) == 0
    assert e.inconsistent > 0


def test_smooth_normals_are_welded_and_symmetric_at_corners():
    positions, faces = _split(trimesh.creation.box())
    e = feature_edges(positions, faces)
    corner = np.abs(e.smooth_normals)
    assert np.allclose(corner, 1 / np.sqrt(3), atol=1e-6)


def test_closed_side_says_which_faces_a_camera_outside_never_sees():
    box = trimesh.creation.box()
    two = trimesh.util.concatenate([box, box.copy().apply_translation([3, 0, 0])])
    flipped = two.faces[:12][:, ::-1]
    cases = {
        "outward box": (box.vertices, box.faces, 1),
        "STL-style soup of it (welded)": (*_split(box), 1),
        "inward box": (box.vertices, box.faces[:, ::-1], -1),
        "two outward pieces": (two.vertices, two.faces, 1),
        # each piece closed and consistent, but one inside out: either side may show
        "one piece inverted": (two.vertices, np.r_[flipped, two.faces[12:]], 0),
        "open box": (box.vertices, box.faces[box.face_normals[:, 2] < 0.5], 0),
        "inconsistent winding": (box.vertices, np.r_[box.faces[:1, ::-1], box.faces[1:]], 0),
    }
    for name, (positions, faces, side) in cases.items():
        assert feature_edges(positions, faces).closed_side == side, name


def test_closed_side_of_a_small_box_far_from_the_origin():
    box = trimesh.creation.box(extents=(1e-3, 1e-3, 1e-3)).apply_translation([1e4, -3e4, 2e4])
    assert feature_edges(box.vertices, box.faces).closed_side == 1
    assert feature_edges(box.vertices, box.faces[:, ::-1]).closed_side == -1
