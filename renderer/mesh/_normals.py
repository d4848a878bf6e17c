"""Crease-aware vertex normals, vectorised (no per-vertex Python loops).

A file without normals (STL, most OFF/PLY, many OBJ) gets normals the way a DCC tool's "auto
smooth" would make them: around each vertex, the corners of faces joined across welded edges
(``renderer.mesh.topology``) whose dihedral angle is below the smoothing angle share one
angle-weighted normal; across sharper edges the vertex is split. Curved CAD surfaces come out
smooth and their feature lines stay crisp — face normals would make every triangle its own cel
band; fully smooth normals would smear the shading over fandisk's creases.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from renderer.mesh import topology


def row_ids(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ids of identical rows, numbered in lexicographic row order (``np.unique(rows, axis=0)``'s
    numbering): (first index of each unique row, inverse (n,)).

    Each column becomes a rank (float32 values by their bits, integer ids as they are), then
    ranks are combined pairwise (rank × count + next), every step one 1-D sort on an integer
    key (``topology.dense_ids``): ~8× faster at 3M rows than ranking each column with
    ``np.unique``, and far faster than a row-wise (void / axis=0) unique.
    """
    rows = np.asarray(rows)
    n = len(rows)
    if n == 0 or rows.shape[1] == 0:
        return np.zeros(min(n, 1), dtype=np.int64), np.zeros(n, dtype=np.int64)
    rank, count = _column_rank(rows[:, 0])
    first = None
    for k in range(1, rows.shape[1]):
        col, col_count = _column_rank(rows[:, k])
        first, rank, count = topology.dense_ids(rank * col_count + col, count * col_count)
    if first is None:
        first, rank, count = topology.dense_ids(rank, count)
    return first, rank


def _column_rank(col: np.ndarray) -> tuple[np.ndarray, int]:
    """(dense rank of each value in ascending order, distinct count) of one column."""
    if col.dtype.kind == "f":
        col = col + 0.0  # -0.0 and 0.0 are the same position
        as32 = col.astype(np.float32)
        if np.array_equal(as32, col):  # float32 values (every STL, most PLY): sortable bits
            _, rank, count = topology.dense_ids(_sortable_bits(as32), 1 << 32)
            return rank, count
        values, rank = np.unique(col, return_inverse=True)
        return rank.reshape(-1).astype(np.int64), len(values)
    col = col.astype(np.int64)
    lo = int(col.min())
    span = int(col.max()) - lo + 1
    if span <= len(col):  # already ids (the corner keys): their order is the rank order
        return col - lo, span
    _, rank, count = topology.dense_ids(col - lo, span)
    return rank, count


def _sortable_bits(values: np.ndarray) -> np.ndarray:
    """float32 (no NaN, no -0.0) -> int64 in [0, 2**32) in the same order as the values: the
    bits with the sign flipped for positives, all bits flipped for negatives."""
    bits = values.view(np.uint32)
    negative = (bits >> np.uint32(31)).astype(bool)
    return np.where(negative, ~bits, bits | np.uint32(0x80000000)).astype(np.int64)


def _output_vertices(
    rows: np.ndarray, cell: np.ndarray, n_cells: int, group: np.ndarray, n_groups: int
) -> tuple[np.ndarray, np.ndarray]:
    """One output vertex per (exact position and attributes, smoothing group): (the first
    corner of each, the output vertex of each corner).

    rows : (c, k) each corner's position and attributes; cell : (c,) its weld cell; group :
    (c,) its smoothing group, which lies inside one cell.

    In most cells every corner has the same row: there the group is the vertex, and no row
    need be ranked. Only the corners of cells that hold several rows (a UV seam, positions a
    hair apart) are ranked (``row_ids``) and split by row within their groups.
    """
    rep = _first_of_each(cell, n_cells)
    like = rows[rep[cell]]
    differs = rows[:, 0] != like[:, 0]
    for k in range(1, rows.shape[1]):  # column by column: .any(axis=1) is slower
        differs |= rows[:, k] != like[:, k]
    mixed = np.zeros(n_cells, dtype=bool)
    mixed[cell[differs]] = True
    key = group.copy()
    sub = np.flatnonzero(mixed[cell])
    if len(sub):
        _, row = row_ids(rows[sub])
        span = int(row.max()) + 1
        _, pair, _ = topology.dense_ids(group[sub] * span + row, n_groups * span)
        key[sub] = n_groups + pair
    used = np.zeros(n_groups + len(sub), dtype=bool)
    used[key] = True
    remap = np.cumsum(used) - 1
    inverse = remap[key]
    return _first_of_each(inverse, int(remap[-1]) + 1 if len(remap) else 0), inverse


def _first_of_each(ids: np.ndarray, count: int) -> np.ndarray:
    """(count,) the first index at which each of the ids 0 .. count - 1 occurs (each must)."""
    first = np.empty(count, dtype=np.int64)
    first[ids[::-1]] = np.arange(len(ids) - 1, -1, -1)
    return first


@dataclass
class Split:
    """``split``'s result, over the new vertices. ``welded``: the welded topology it built
    (``renderer.mesh.topology.Welded``), renumbered to the new vertices, so feature edges need no
    second weld; face normals, areas and angles in it are from the positions as given."""

    positions: np.ndarray
    normals: np.ndarray
    attributes: list[np.ndarray]
    faces: np.ndarray
    inconsistent: int  # edges whose two faces are wound opposite ways
    welded: topology.Welded


def split_normals(
    positions: np.ndarray,
    faces: np.ndarray,
    attributes: list[np.ndarray],
    smoothing_angle: float,
):
    """``split`` as a tuple: (positions, normals, attributes, faces, inconsistent_edges)."""
    s = split(positions, faces, attributes, smoothing_angle)
    return s.positions, s.normals, s.attributes, s.faces, s.inconsistent


def split(
    positions: np.ndarray,
    faces: np.ndarray,
    attributes: list[np.ndarray],
    smoothing_angle: float,
    geometry: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> Split:
    """Weld (``renderer.mesh.topology``), then split vertices at creases and at attribute
    (uv/colour) seams.

    positions : (n, 3) float64; faces : (m, 3) int64; attributes : per-vertex arrays (n, k)
    geometry : the faces' ``topology.face_corners`` and ``face_normals`` (unit normals,
        doubled areas) when the caller has them (the loader does: it drops zero-area faces
        first), else computed here
    """
    m = len(faces)
    corner_vertex = faces.reshape(-1)
    if geometry is None:
        corners = topology.face_corners(positions, faces)
        geometry = (corners, *topology.face_normals(corners))
    corners, fn, area2 = geometry
    corner_positions = corners.reshape(-1, 3)
    # Welded as the float32 values the mesh keeps: over the same positions, the same grid as
    # feature edges weld (``renderer.mesh.edges``), so a fold smoothed here is a welded crease
    # there. Only the positions faces use set the grid's bounds.
    # The corner angles beside the weld: the two are independent, and a big mesh's load is
    # mostly these.
    weights, cell = topology.side_by_side(
        lambda: topology.corner_angles(corners),
        lambda: topology.weld(corner_positions.astype(np.float32)),
        m >= topology.PARALLEL_FACES,
    )
    n_welded = int(cell.max()) + 1 if m else 0
    welded = cell.reshape(m, 3)

    good = topology.proper(welded, area2)
    he = topology.half_edges(welded, n_welded, good)
    h0, h1 = he.pairs()
    same_dir = he.start[h0] == he.start[h1]
    fa, fb = he.face[h0], he.face[h1]
    cos_limit = np.cos(np.radians(smoothing_angle))
    smooth = np.einsum("ij,ij->i", fn[fa], fn[fb]) >= cos_limit - 1e-9
    smooth &= ~same_dir
    h0, h1, fa, fb = h0[smooth], h1[smooth], fa[smooth], fb[smooth]
    # Union the corners the two faces share: h0's start is h1's end and the other way round.
    s0, s1 = he.slot(h0), he.slot(h1)
    src = np.concatenate([fa * 3 + s0, fa * 3 + (s0 + 1) % 3])
    dst = np.concatenate([fb * 3 + (s1 + 1) % 3, fb * 3 + s1])
    # float64 CSR: the type connected_components works in (it converts anything else first)
    graph = csr_matrix((np.ones(len(src)), (src, dst)), shape=(3 * m, 3 * m))
    _, group = connected_components(graph, directed=False)

    n_groups = int(group.max()) + 1
    # corners are face-major (face * 3 + slot): weights (m, 3) times the face's normal column
    # is each corner's weighted normal, without gathering the normals per corner
    gn = np.stack(
        [
            np.bincount(group, weights=(weights * fn[:, k : k + 1]).reshape(-1), minlength=n_groups)
            for k in range(3)
        ],
        1,
    )
    length = np.linalg.norm(gn, axis=1)

    # Output vertices keep the file's own positions (welding only decides which corners meet)
    rows = (
        np.hstack([corner_positions, *[a[corner_vertex].astype(np.float64) for a in attributes]])
        if attributes
        else corner_positions
    )
    first, inverse = _output_vertices(rows, cell, n_welded, group, n_groups)
    src_vertex = corner_vertex[first]
    out_group = group[first]
    normals = gn[out_group] / np.where(length > 0, length, 1.0)[out_group, None]
    # a group whose weights cancel (slivers) falls back to its face's normal
    bad = length[out_group] <= 1e-12
    normals[bad] = fn[first[bad] // 3]
    ids = welded.reshape(-1)[first]  # each output vertex's weld cell
    topo = topology.Welded(ids, n_welded, welded, fn, area2, weights, good, he)
    return Split(
        positions[src_vertex],
        normals,
        [a[src_vertex] for a in attributes],
        inverse.reshape(m, 3),
        int(same_dir.sum()),
        topo,
    )
