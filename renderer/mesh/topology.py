"""Welded topology of a triangle mesh: which positions are one vertex, which faces share an edge,
and each face's normal and corner angles. Pure numpy.

Normal generation (``renderer.mesh._normals``) and feature edges (``renderer.mesh.edges``) both
build on this module, so a fold that the loader smooths across is the same fold that feature edges
call one welded crease, never a hard cel edge beside a welded line.

One welding rule: positions in the same cell of a grid whose step is ``WELD_TOLERANCE`` × the
bounding-box diagonal are one vertex (positions that differ by 1e-9 in a unit-sized mesh are the
same vertex). Faces whose corners weld together, or whose area is zero, take no part in the
adjacency: in welded topology they are not triangles.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

A = TypeVar("A")
B = TypeVar("B")

#: the weld grid's step, as a fraction of the bounding-box diagonal
WELD_TOLERANCE = 1e-6

# Largest value a packed sort key may take (keys are int64 and must stay non-negative).
_INT64_LIMIT = 1 << 62


def weld(positions: np.ndarray, tolerance: float = WELD_TOLERANCE) -> np.ndarray:
    """(n, 3) positions -> (n,) int64 welded id. Positions closer than ``tolerance`` × the
    bounding-box diagonal (on a grid) share an id.

    Ids are the ranks of the grid cells in lexicographic (x, y, z) order, the same numbering as
    ``np.unique(cells, axis=0)``; the cells are packed into one int64 per vertex (mixed radix,
    which keeps that order) so a single 1-D sort does the work.
    """
    p = np.asarray(positions, dtype=np.float64)
    if len(p) == 0:
        return np.zeros(0, dtype=np.int64)
    lo, hi = bounds(p)
    step = max(float(np.linalg.norm(hi - lo)) * tolerance, 1e-30)
    q = np.round((p - lo) / step).astype(np.int64)
    finite = bool(np.isfinite(lo).all() and np.isfinite(hi).all())
    # The largest cell per axis (rounding is monotonic, so it is the cell of ``hi``).
    radix = [int(v) + 1 for v in np.round((hi - lo) / step)] if finite else [0, 0, 0]
    if not finite or radix[0] * radix[1] * radix[2] > _INT64_LIMIT:
        # Non-finite input or a grid too fine to pack: the general (slower) row unique.
        _, inverse = np.unique(q, axis=0, return_inverse=True)
        return inverse.reshape(-1).astype(np.int64)
    packed = (q[:, 0] * radix[1] + q[:, 1]) * radix[2] + q[:, 2]
    order = np.argsort(packed)
    sp = packed[order]
    ids = np.empty(len(p), dtype=np.int64)
    ids[0] = 0
    np.cumsum(sp[1:] != sp[:-1], out=ids[1:])
    wid = np.empty(len(p), dtype=np.int64)
    wid[order] = ids
    return wid


#: faces from which a mesh's independent numpy steps run on two threads (below, a thread costs
#: more than it saves)
PARALLEL_FACES = 50_000


def side_by_side(beside: Callable[[], A], main: Callable[[], B], parallel: bool) -> tuple[A, B]:
    """(beside(), main()), ``beside`` on a second thread while ``main`` runs on this one when
    ``parallel``: numpy lets go of the GIL in its sorts and array loops, so two independent
    steps of a big mesh's load share the two cores."""
    if not parallel:
        return beside(), main()
    with ThreadPoolExecutor(1) as pool:
        future = pool.submit(beside)
        done = main()
        return future.result(), done


def bounds(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) of each column of (k, 3) ``p``: ``p.min(axis=0), p.max(axis=0)`` column by
    column, which numpy does four times faster for three columns (a 3M-corner STL: 190 ->
    40 ms)."""
    lo = np.array([p[:, k].min() for k in range(p.shape[1])])
    hi = np.array([p[:, k].max() for k in range(p.shape[1])])
    return lo, hi


def norm3(v: np.ndarray) -> np.ndarray:
    """Row lengths of an (k, 3) array: ``np.linalg.norm(v, axis=1)``, bit for bit (same
    products, summed in the same order), without its temporaries."""
    x, y, z = v[:, 0], v[:, 1], v[:, 2]
    return np.sqrt(x * x + y * y + z * z)


def cross3(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row cross products of two (k, 3) arrays: ``np.cross(u, v)``, bit for bit."""
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    u0, u1, u2 = u[:, 0], u[:, 1], u[:, 2]
    v0, v1, v2 = v[:, 0], v[:, 1], v[:, 2]
    out[:, 0] = u1 * v2 - u2 * v1
    out[:, 1] = u2 * v0 - u0 * v2
    out[:, 2] = u0 * v1 - u1 * v0
    return out


def face_corners(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3, 3) float64: each face's three corner positions."""
    return np.take(np.asarray(positions, dtype=np.float64), faces, axis=0)


def face_normals(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit normals (m, 3), doubled areas (m,)) of faces given by ``face_corners``; a
    zero-area face gets the zero vector."""
    cross = cross3(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    area2 = norm3(cross)
    unit = np.divide(cross, area2[:, None], out=np.zeros_like(cross), where=area2[:, None] > 0)
    return unit, area2


def corner_angles(corners: np.ndarray) -> np.ndarray:
    """(m, 3) interior angle at each corner, radians (the weight a corner's face normal gets in
    a vertex normal: angle weighting gives a cube corner the symmetric diagonal)."""
    # Corner k's sides are edge[k] and -edge[k+2]; each side's length is computed once.
    edge = [corners[:, (k + 1) % 3] - corners[:, k] for k in range(3)]
    length = [norm3(e) for e in edge]
    angles = np.empty(corners.shape[:2])
    for k in range(3):
        k2 = (k + 2) % 3
        sides = np.maximum(length[k] * length[k2], 1e-300)
        cos = -np.einsum("ij,ij->i", edge[k], edge[k2]) / sides
        angles[:, k] = np.arccos(np.clip(cos, -1.0, 1.0))
    return angles


def proper(welded_faces: np.ndarray, area2: np.ndarray) -> np.ndarray:
    """(m,) bool: faces that are triangles in welded topology (three distinct welded corners,
    non-zero area). Only these have edges."""
    f = welded_faces
    return (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0]) & (area2 > 0)


def sort_half_edges(key: np.ndarray, key_limit: int) -> tuple[np.ndarray, np.ndarray]:
    """Stable ascending order of ``key`` (values in [0, key_limit)) and the sorted keys.

    The position is packed into the low bits so an (unstable, much faster) value sort gives the
    stable order; falls back to a stable argsort when the packed key would not fit in int64.
    """
    h = len(key)
    shift = max(h - 1, 1).bit_length()
    if key_limit << shift <= _INT64_LIMIT:
        packed = np.sort((key << shift) | np.arange(h, dtype=np.int64))
        return packed & ((1 << shift) - 1), packed >> shift
    order = np.argsort(key, kind="stable")
    return order, key[order]


def dense_ids(key: np.ndarray, key_limit: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Ids of equal values of ``key`` (values in [0, key_limit)), numbered in ascending value
    order: (first index of each distinct value, inverse (n,), distinct count).

    ``np.unique(key, return_inverse=True)`` by one packed value sort (``sort_half_edges``),
    several times faster than its argsort; the first index of each value comes with it.
    """
    key = np.asarray(key, dtype=np.int64).reshape(-1)
    n = len(key)
    if n == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), 0
    order, sorted_key = sort_half_edges(key, key_limit)
    new = np.empty(n, dtype=bool)
    new[0] = True
    np.not_equal(sorted_key[1:], sorted_key[:-1], out=new[1:])
    ids = np.cumsum(new) - 1
    inverse = np.empty(n, dtype=np.int64)
    inverse[order] = ids
    return order[new], inverse, int(ids[-1]) + 1


@dataclass
class HalfEdges:
    """The half-edges of a mesh's proper faces, grouped by undirected welded edge.

    Half-edge ``j`` runs ``start[j] -> end[j]`` (welded ids) along side ``slot(j)`` of face
    ``face[j]`` (side k joins corner k to corner k + 1); ``opposite[j]`` is that face's third
    vertex. Half-edges are numbered side-major (every face's side 0, then side 1, then side 2).

    order : (h,) half-edge ids sorted by undirected edge, stably (an edge's faces in face order)
    key : (h,) the sorted edge keys, ``min * n_welded + max`` of the two welded ids
    is_start : (h,) bool, the first sorted half-edge of each edge
    starts, counts : (e,) where each edge's run begins in ``order`` and how many faces use it
    """

    face: np.ndarray
    start: np.ndarray
    end: np.ndarray
    opposite: np.ndarray
    n_faces: int
    order: np.ndarray
    key: np.ndarray
    is_start: np.ndarray
    starts: np.ndarray
    counts: np.ndarray

    def slot(self, j: np.ndarray) -> np.ndarray:
        return j // max(self.n_faces, 1)

    def pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """The two half-edges (first, second in face order) of every edge used by exactly two
        faces, in edge-key order. They run the same way along the edge when the two faces are
        wound inconsistently."""
        s = self.starts[self.counts == 2]
        return self.order[s], self.order[s + 1]


def half_edges(welded_faces: np.ndarray, n_welded: int, keep: np.ndarray) -> HalfEdges:
    """Half-edges of ``welded_faces[keep]`` (see ``proper``); ``n_welded`` bounds the ids."""
    nw1 = max(n_welded, 1)
    gi = np.flatnonzero(keep)
    fg = welded_faces[gi]
    start = fg.T.reshape(-1)
    end = fg[:, [1, 2, 0]].T.reshape(-1)
    opposite = fg[:, [2, 0, 1]].T.reshape(-1)
    key = np.minimum(start, end) * nw1 + np.maximum(start, end)
    order, key = sort_half_edges(key, nw1 * nw1)
    h = len(key)
    is_start = np.empty(h, dtype=bool)
    if h:
        is_start[0] = True
        np.not_equal(key[1:], key[:-1], out=is_start[1:])
    starts = np.flatnonzero(is_start)
    counts = np.diff(np.r_[starts, h])
    return HalfEdges(
        np.tile(gi, 3), start, end, opposite, len(gi), order, key, is_start, starts, counts
    )


@dataclass
class Welded:
    """A mesh's welded topology, as feature edges need it (``renderer.mesh.edges``): the welded
    id of every vertex, the welded faces, per-face normals, doubled areas and corner angles, which
    faces are proper, and their half-edges. Normal generation builds exactly this on its way,
    so the loader hands it on and feature edges cost no second weld (``Split.welded``).
    """

    ids: np.ndarray  # (n,) welded id of each vertex
    count: int  # distinct welded positions
    faces: np.ndarray  # (m, 3) welded ids
    unit: np.ndarray  # (m, 3) unit face normals (zero for zero-area faces)
    area2: np.ndarray  # (m,)
    angles: np.ndarray  # (m, 3) corner angles
    good: np.ndarray  # (m,) bool, ``proper``
    half: HalfEdges


def welded(positions: np.ndarray, faces: np.ndarray) -> Welded:
    """The ``Welded`` topology of a mesh given as positions (n, 3) and faces (m, 3)."""
    ids = weld(positions)
    count = int(ids.max()) + 1 if len(ids) else 0
    f = ids[faces] if len(faces) else np.zeros((0, 3), dtype=np.int64)
    corners = face_corners(positions, faces)
    unit, area2 = face_normals(corners)
    good = proper(f, area2)
    angles = corner_angles(corners) if len(faces) else np.zeros((0, 3))
    return Welded(ids, count, f, unit, area2, angles, good, half_edges(f, count, good))
