"""One topology for normals and feature edges: welding, half-edge pairing, face normals."""

import numpy as np
import pytest
import trimesh

from renderer.mesh import DEFAULT_SMOOTHING_ANGLE, load
from renderer.mesh._normals import split_normals
from renderer.mesh.edges import edges_of, feature_edges
from renderer.mesh.topology import (
    corner_angles,
    cross3,
    face_corners,
    face_normals,
    half_edges,
    norm3,
    proper,
    sort_half_edges,
    weld,
)

# -- the fold the issue names: two triangles, their shared edge 1e-9 apart in one of them -------


def _fold_obj(degrees: float, offset: float = 1e-9) -> bytes:
    """Two triangles of their own vertices meeting along the y axis with a ``degrees`` fold.
    The second triangle's copies of the shared edge sit ``offset`` off in x (a value float32
    keeps, so the positions really differ in the loaded mesh)."""
    t = np.radians(degrees)
    d = (-np.cos(t), 0.5, np.sin(t))
    verts = [(0, 0, 0), (1, 0.5, 0), (0, 1, 0), (offset, 0, 0), (offset, 1, 0), d]
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in verts]
    lines += ["f 1 2 3", "f 4 5 6"]  # normals +z and +z tipped towards +x by ``degrees``
    return ("\n".join(lines) + "\n").encode()


def _normals_at(mesh, x: float, y: float) -> np.ndarray:
    """The normals of every vertex at (x, y, 0) give or take 1e-6 (both copies of a corner)."""
    at = np.linalg.norm(mesh.positions - np.array([x, y, 0], np.float32), axis=1) < 1e-6
    assert at.sum() == 2, "both triangles' copies of the corner survive as vertices"
    return mesh.normals[at]


def _tipped(degrees: float) -> np.ndarray:
    t = np.radians(degrees)
    return np.array([np.sin(t), 0.0, np.cos(t)])


def test_fold_whose_edge_differs_by_1e9_is_welded_for_normals_and_edges():
    assert DEFAULT_SMOOTHING_ANGLE == 40
    mesh = load(_fold_obj(20), "fold.obj")
    positions = mesh.positions.astype(np.float64)
    assert len(np.unique(positions, axis=0)) == 6  # the 1e-9 really is in the loaded positions
    # smooth across: each shared corner's two copies carry the same normal, the bisector
    for y in (0.0, 1.0):
        both = _normals_at(mesh, 0.0, y)
        np.testing.assert_allclose(both, [_tipped(10), _tipped(10)], atol=1e-6)
    # the outer corners keep their own faces' normals
    np.testing.assert_allclose(_normals_at_single(mesh, 1.0, 0.5), _tipped(0), atol=1e-6)
    # feature edges weld the same way: one 20° crease, the four outer edges open
    e = edges_of(mesh)
    assert e.welded_vertices == 4
    assert len(e.crease) == 1 and e.crease_angles[0] == pytest.approx(20, abs=1e-4)
    assert len(e.creases(DEFAULT_SMOOTHING_ANGLE)) == 0
    assert len(e.boundary) == 4 and len(e.adjacency) == 1 and e.inconsistent == 0
    (a, b) = sorted(positions[e.crease[0], 1])
    assert (a, b) == (0.0, 1.0)  # the crease is the shared edge along y


def _normals_at_single(mesh, x: float, y: float) -> np.ndarray:
    at = np.linalg.norm(mesh.positions - np.array([x, y, 0], np.float32), axis=1) < 1e-6
    assert at.sum() == 1
    return mesh.normals[at][0]


def test_a_60_degree_fold_splits_normals_and_is_a_crease_above_40():
    mesh = load(_fold_obj(60), "fold.obj")
    for y in (0.0, 1.0):
        both = _normals_at(mesh, 0.0, y)
        order = np.argsort(both[:, 0])  # the +z copy first, then the tipped one
        np.testing.assert_allclose(both[order], [_tipped(0), _tipped(60)], atol=1e-6)
    e = edges_of(mesh)
    assert e.welded_vertices == 4
    assert len(e.creases(DEFAULT_SMOOTHING_ANGLE)) == 1
    assert e.crease_angles[0] == pytest.approx(60, abs=1e-4)


def test_smoothing_angle_is_the_load_time_split():
    # the 60° fold, smoothed when the caller's smoothing angle is above it
    mesh = load(_fold_obj(60), "fold.obj", smoothing_angle=70)
    np.testing.assert_allclose(_normals_at(mesh, 0.0, 0.0), [_tipped(30)] * 2, atol=1e-6)
    assert any("smoothing angle (70°)" in w for w in mesh.warnings)


def test_positions_a_grid_step_apart_stay_apart():
    # 1e-3 of the diagonal is a thousand weld steps: a real gap, split normals, open edges
    mesh = load(_fold_obj(20, offset=1e-3), "fold.obj")
    np.testing.assert_allclose(_normals_at_single(mesh, 0.0, 0.0), _tipped(0), atol=1e-6)
    e = edges_of(mesh)
    assert e.welded_vertices == 6 and len(e.crease) == 0 and len(e.boundary) == 6


# -- welding ------------------------------------------------------------------------------------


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
    rng = np.random.default_rng(7)
    p = rng.normal(size=(5000, 3)) * rng.uniform(1e-3, 1e3, (5000, 1))
    p = np.concatenate([p, p[::3] + 1e-12, p[:50]])  # welded duplicates
    for tol in (1e-6, 1e-3, 1e-9):  # 1e-9: too fine to pack, the row-unique fallback
        assert np.array_equal(weld(p, tol), _weld_reference(p, tol))
    q = rng.normal(size=(5000, 3))
    assert np.array_equal(norm3(p), np.linalg.norm(p, axis=1))
    assert np.array_equal(cross3(p[:5000], q), np.cross(p[:5000], q))
    key = rng.integers(0, 50, 4000)
    for limit in (50, 1 << 61):  # packed value sort, and the stable-argsort fallback
        order, sorted_key = sort_half_edges(key, limit)
        assert np.array_equal(order, np.argsort(key, kind="stable"))
        assert np.array_equal(sorted_key, np.sort(key))


# -- faces and half-edges -------------------------------------------------------------------------


def test_face_normals_and_corner_angles_of_a_right_triangle():
    corners = face_corners(
        np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0]], float), np.array([[0, 1, 2]])
    )
    unit, area2 = face_normals(corners)
    assert np.array_equal(unit, [[0, 0, 1]]) and area2[0] == 2
    np.testing.assert_allclose(corner_angles(corners)[0].sum(), np.pi)
    np.testing.assert_allclose(corner_angles(corners)[0, 0], np.pi / 2)


def test_box_pairs_every_edge_once_and_a_flipped_face_runs_the_same_way():
    box = trimesh.creation.box()
    faces = np.asarray(box.faces, np.int64)
    area2 = face_normals(face_corners(box.vertices, faces))[1]
    he = half_edges(faces, 8, proper(faces, area2))
    h0, h1 = he.pairs()
    assert len(h0) == 18 and (he.counts == 2).all()
    assert (he.start[h0] == he.end[h1]).all() and (he.end[h0] == he.start[h1]).all()
    flipped = faces.copy()
    flipped[0] = flipped[0, ::-1]
    he = half_edges(flipped, 8, proper(flipped, area2))
    h0, h1 = he.pairs()
    same = he.start[h0] == he.start[h1]
    assert same.sum() == 3  # the flipped face's three edges
    assert (np.minimum(he.face[h0[same]], he.face[h1[same]]) == 0).all()


def test_a_face_whose_corners_weld_has_no_edges_and_its_neighbours_meet_across_it():
    # a strip of two triangles with a sliver between them whose short side is 1e-9 long
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1e-9, 0], [1, 1, 0]], float)
    faces = np.array([[0, 1, 2], [1, 3, 2], [3, 4, 2]])
    welded = weld(p)[faces]
    area2 = face_normals(face_corners(p, faces))[1]
    keep = proper(welded, area2)
    assert keep.tolist() == [True, False, True]
    he = half_edges(welded, 4, keep)
    h0, h1 = he.pairs()
    assert he.face[h0].tolist() == [0] and he.face[h1].tolist() == [2]
    # normals: the flat strip is smooth across the sliver (one normal per welded corner)
    _, normals, _, _, inconsistent = split_normals(p, faces, [], 40.0)
    np.testing.assert_allclose(normals, np.tile([0, 0, 1.0], (len(normals), 1)), atol=1e-12)
    assert inconsistent == 0


def test_normals_and_edges_use_one_weld_on_a_split_sphere():
    # an STL-like sphere (every triangle its own corners) with 1e-10 of noise on every corner
    s = trimesh.creation.icosphere(3)
    noise = np.random.default_rng(3).normal(0, 1e-10, (3 * len(s.faces), 3))
    v = s.vertices[s.faces].reshape(-1, 3) + noise
    faces = np.arange(len(v)).reshape(-1, 3)
    e = feature_edges(v, faces)
    assert e.welded_vertices == len(s.vertices) and len(e.boundary) == 0
    assert len(e.creases(DEFAULT_SMOOTHING_ANGLE)) == 0
    pos, normals, _, _, inconsistent = split_normals(v, faces, [], DEFAULT_SMOOTHING_ANGLE)
    assert len(pos) == len(v) and inconsistent == 0  # the file's positions, each kept
    # smooth everywhere: all copies of a welded vertex carry one normal, close to radial
    wid = weld(pos.astype(np.float32))
    for k in range(3):
        lo = np.full(len(s.vertices), np.inf)
        hi = np.full(len(s.vertices), -np.inf)
        np.minimum.at(lo, wid, normals[:, k])
        np.maximum.at(hi, wid, normals[:, k])
        assert (hi - lo).max() == 0
    radial = pos / np.linalg.norm(pos, axis=1, keepdims=True)
    assert (np.einsum("ij,ij->i", normals, radial) > np.cos(np.radians(1))).all()


def test_row_ids_number_rows_as_the_row_unique_does():
    from renderer.mesh._normals import row_ids

    rng = np.random.default_rng(3)
    p32 = rng.normal(size=(3000, 3)).astype(np.float32)
    p32[::7, 1] = -0.0  # -0.0 and 0.0 are one position
    p32[1::7, 1] = 0.0
    for rows in (
        np.concatenate([p32, p32[::2]]).astype(np.float64),  # float32 values: the bits path
        np.concatenate([p32, p32[::2]]).astype(np.float64) + 1e-12,  # float64 values
        rng.integers(0, 40, (5000, 2)),  # ids
        rng.integers(-(1 << 40), 1 << 40, (5000, 2)) // (1 << 38),  # sparse negative ints
    ):
        unique, inverse = np.unique(rows + 0, axis=0, return_inverse=True)
        first, ids = row_ids(rows)
        assert np.array_equal(ids, inverse.reshape(-1))
        assert np.array_equal(rows[first] + 0, unique)
        assert all(first[i] == np.flatnonzero(ids == i)[0] for i in (0, len(first) - 1))


def test_a_uv_seam_keeps_both_vertices_and_one_smooth_normal():
    # two coplanar triangles whose shared edge has other texture coordinates on each side
    positions = np.array(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float64
    )
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    uv = np.array([[0, 0], [1, 0], [0, 1], [0.5, 0], [1, 1], [0.5, 1]])
    out_p, out_n, (out_uv,), out_f, _ = split_normals(positions, faces, [uv], 40.0)
    assert len(out_p) == 6  # the seam's two corners each keep their own uv
    assert sorted(map(tuple, out_uv[out_f].reshape(-1, 2))) == sorted(map(tuple, uv))
    np.testing.assert_array_equal(out_n, np.tile([0.0, 0.0, 1.0], (6, 1)))
    # without the seam the shared corners are one vertex each
    out_p, *_ = split_normals(positions, faces, [], 40.0)
    assert len(out_p) == 4
