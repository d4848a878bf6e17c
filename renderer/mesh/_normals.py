"""Crease-aware vertex normals, vectorised (no per-vertex Python loops).

A file without normals (STL, most OFF/PLY, many OBJ) gets normals the way a DCC tool's "auto
smooth" would make them: around each vertex, the corners of faces joined across edges whose
dihedral angle is below ``crease_angle`` share one angle-weighted normal; across sharper edges
the vertex is split. Curved CAD surfaces come out smooth and their feature lines stay crisp —
face normals would make every triangle its own cel band; fully smooth normals would smear the
shading over fandisk's creases.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def row_ids(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ids of identical rows: (first index of each unique row, inverse (n,)).

    Column by column through 1-D ``np.unique`` on integer keys: several times faster than a
    row-wise (void / axis=0) unique, which sorts byte strings.
    """
    rows = np.asarray(rows)
    if rows.dtype.kind == "f":
        rows = rows + 0.0  # -0.0 and 0.0 are the same position
    rank = np.zeros(len(rows), dtype=np.int64)
    for k in range(rows.shape[1]):
        _, col = np.unique(rows[:, k], return_inverse=True)
        combined = rank * (int(col.max(initial=0)) + 1) + col.reshape(-1)
        _, rank = np.unique(combined, return_inverse=True)
        rank = rank.reshape(-1)
    first = np.full(int(rank.max(initial=-1)) + 1, len(rows), dtype=np.int64)
    np.minimum.at(first, rank, np.arange(len(rows)))
    return first, rank


def face_normals(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit normals (m, 3) float64, doubled areas (m,))."""
    p = positions[faces]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    length = np.linalg.norm(cross, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(length[:, None] > 0, cross / length[:, None], 0.0)
    return unit, length


def corner_angles(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) interior angle at each corner, radians."""
    p = positions[faces]
    angles = np.empty(faces.shape, dtype=np.float64)
    for k in range(3):
        a = p[:, (k + 1) % 3] - p[:, k]
        b = p[:, (k + 2) % 3] - p[:, k]
        na = np.linalg.norm(a, axis=1)
        nb = np.linalg.norm(b, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = (a * b).sum(axis=1) / (na * nb)
        angles[:, k] = np.arccos(np.clip(np.nan_to_num(cos, nan=1.0), -1.0, 1.0))
    return angles


def edge_pairs(welded: np.ndarray):
    """Faces sharing an edge, for edges used by exactly two faces.

    Returns (face_a, face_b, corners_a (k, 2), corners_b (k, 2), same_direction (k,) bool):
    corners are flat corner ids (face * 3 + slot) of the edge's lower and higher vertex in each
    face; ``same_direction`` marks edges both faces traverse the same way (inconsistent winding).
    """
    m = len(welded)
    slot0 = np.tile(np.arange(3), m)
    slot1 = (slot0 + 1) % 3
    face = np.repeat(np.arange(m), 3)
    v0 = welded[face, slot0].astype(np.int64)
    v1 = welded[face, slot1].astype(np.int64)
    forward = v0 < v1
    lo = np.where(forward, v0, v1)
    hi = np.where(forward, v1, v0)
    c_lo = face * 3 + np.where(forward, slot0, slot1)
    c_hi = face * 3 + np.where(forward, slot1, slot0)
    key = lo * (int(welded.max()) + 1) + hi
    order = np.argsort(key, kind="stable")
    key = key[order]
    start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    count = np.diff(np.r_[start, len(key)])
    two = start[count == 2]
    a, b = order[two], order[two + 1]
    return (
        face[a],
        face[b],
        np.stack([c_lo[a], c_hi[a]], axis=1),
        np.stack([c_lo[b], c_hi[b]], axis=1),
        forward[a] == forward[b],
    )


def crease_split(
    positions: np.ndarray,
    faces: np.ndarray,
    attributes: list[np.ndarray],
    crease_angle: float,
):
    """Weld by position, then split vertices at creases and at attribute (uv/colour) seams.

    positions : (n, 3) float64; faces : (m, 3) int64; attributes : per-vertex arrays (n, k)
    Returns (positions, normals, attributes, faces, inconsistent_edges) for the new vertices.
    """
    m = len(faces)
    _, pos_id = row_ids(positions)
    welded = pos_id[faces]
    if attributes:
        _, attr_id = row_ids(np.hstack([positions, *[a.astype(np.float64) for a in attributes]]))
    else:
        attr_id = pos_id
    fn, _ = face_normals(positions, faces)
    weights = corner_angles(positions, faces)

    fa, fb, ca, cb, same_dir = edge_pairs(welded)
    cos_limit = np.cos(np.radians(crease_angle))
    smooth = (fn[fa] * fn[fb]).sum(axis=1) >= cos_limit - 1e-9
    smooth &= ~same_dir
    # union corners around a shared vertex when the edge between their faces is smooth
    src = np.concatenate([ca[smooth, 0], ca[smooth, 1]])
    dst = np.concatenate([cb[smooth, 0], cb[smooth, 1]])
    graph = coo_matrix((np.ones(len(src), dtype=np.int8), (src, dst)), shape=(3 * m, 3 * m))
    _, group = connected_components(graph, directed=False)

    corner_face = np.repeat(np.arange(m), 3)
    w = weights.reshape(-1)[:, None] * fn[corner_face]
    n_groups = int(group.max()) + 1
    gn = np.stack([np.bincount(group, weights=w[:, k], minlength=n_groups) for k in range(3)], 1)
    length = np.linalg.norm(gn, axis=1)
    corner_normal = gn[group] / np.where(length > 0, length, 1.0)[group, None]
    # a group whose weights cancel (slivers) falls back to its face's normal
    bad = length[group] <= 1e-12
    corner_normal[bad] = fn[corner_face[bad]]

    # one output vertex per (attribute-distinct vertex, smoothing group)
    key = np.stack([attr_id[faces.reshape(-1)], group], axis=1).astype(np.int64)
    first, inverse = row_ids(key)
    src_vertex = faces.reshape(-1)[first]
    return (
        positions[src_vertex],
        corner_normal[first],
        [a[src_vertex] for a in attributes],
        inverse.reshape(m, 3),
        int(same_dir.sum()),
    )
