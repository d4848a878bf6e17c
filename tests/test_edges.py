"""Feature edges on welded topology (no GL)."""

import numpy as np
import trimesh

from renderer.edges import feature_edges, weld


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


def test_weld_tolerance():
    p = np.array([[0, 0, 0], [1e-9, 0, 0], [1, 1, 1]], float)
    wid = weld(p)
    assert wid[0] == wid[1] != wid[2]


def _weld_reference(positions, tolerance=1e-6):
    """The row-unique formulation ``weld`` must reproduce exactly."""
    p = np.asarray(positions, dtype=np.float64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    step = max(float(np.linalg.norm(hi - lo)) * tolerance, 1e-30)
    q = np.round((p - lo) / step).astype(np.int64)
    return np.unique(q, axis=0, return_inverse=True)[1].reshape(-1)


def test_fast_paths_match_the_general_numpy_forms():
    from renderer.edges import _cross3, _norm3, _sort_half_edges

    rng = np.random.default_rng(7)
    p = rng.normal(size=(5000, 3)) * rng.uniform(1e-3, 1e3, (5000, 1))
    p = np.concatenate([p, p[::3] + 1e-12, p[:50]])  # welded duplicates
    for tol in (1e-6, 1e-3, 1e-9):  # 1e-9: too fine to pack, the row-unique fallback
        assert np.array_equal(weld(p, tol), _weld_reference(p, tol))
    q = rng.normal(size=(5000, 3))
    assert np.array_equal(_norm3(p), np.linalg.norm(p, axis=1))
    assert np.array_equal(_cross3(p[:5000], q), np.cross(p[:5000], q))
    key = rng.integers(0, 50, 4000)
    for limit in (50, 1 << 61):  # packed value sort, and the stable-argsort fallback
        order, sorted_key = _sort_half_edges(key, limit)
        assert np.array_equal(order, np.argsort(key, kind="stable"))
        assert np.array_equal(sorted_key, np.sort(key))
