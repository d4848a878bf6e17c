"""Feature edges of a triangle mesh: creases, material borders, open boundaries, and the
adjacency the silhouette pass needs. Pure numpy.

Everything is computed on *position-welded* topology: loaders split a vertex wherever its
normal or UV changes (hard edges, UV seams, STL's three vertices per triangle), and an edge
between split copies is still one edge of the surface. Without welding, every UV seam would be a
false "boundary" and every STL a wireframe.

Edges are returned as pairs of indices into the mesh's *original* vertex array (one
representative per welded position), so the GPU draws them from the mesh's own vertex buffer.
"""

from dataclasses import dataclass

import numpy as np


@dataclass
class FeatureEdges:
    """Edges of one mesh.

    boundary : (b, 2) uint32   edges used by exactly one face
    boundary_opposite : (b,) uint32  the third vertex of each boundary edge's face
    material : (c, 2) uint32   edges whose faces have different material ids
    crease : (d, 2) uint32     edges between two or more faces, sorted by dihedral angle,
                               largest first, so any threshold is a prefix (see ``crease_count``)
    crease_angles : (d,) float32   angle between the face normals, degrees, descending
    adjacency : (s, 4) uint32  manifold, consistently wound edges as (v0, v1, a, b): face
                               (v0, v1, a) and face (v1, v0, b), for silhouette detection
    smooth_normals : (n, 3) float32  angle-weighted normals averaged over welded positions, per
                               original vertex (the inverted-hull extrusion direction)
    welded_vertices : int      distinct positions
    inconsistent : int         edges whose two faces are wound in opposite directions
    nonmanifold : int          edges shared by more than two faces
    """

    boundary: np.ndarray
    boundary_opposite: np.ndarray
    material: np.ndarray
    crease: np.ndarray
    crease_angles: np.ndarray
    adjacency: np.ndarray
    smooth_normals: np.ndarray
    welded_vertices: int
    inconsistent: int
    nonmanifold: int

    def crease_count(self, angle: float) -> int:
        """How many of ``crease`` (a prefix) have a dihedral angle strictly above ``angle``."""
        # crease_angles is descending; count entries > angle.
        return int(np.searchsorted(-self.crease_angles, -float(angle), side="left"))

    def creases(self, angle: float) -> np.ndarray:
        return self.crease[: self.crease_count(angle)]

    @property
    def nbytes(self) -> int:
        arrays = (self.boundary, self.boundary_opposite, self.material, self.crease,
                  self.crease_angles, self.adjacency, self.smooth_normals)
        return sum(a.nbytes for a in arrays)


# Creases shallower than this are never drawn (any threshold below is treated as this), which
# keeps the crease list of a finely tessellated smooth mesh short.
MIN_CREASE_ANGLE = 1.0


# Largest value a packed sort key may take (keys are int64 and must stay non-negative).
_INT64_LIMIT = 1 << 62


def weld(positions: np.ndarray, tolerance: float = 1e-6) -> np.ndarray:
    """(n, 3) positions -> (n,) int64 welded id. Positions closer than ``tolerance`` × the
    bounding-box diagonal (on a grid) share an id.

    Ids are the ranks of the grid cells in lexicographic (x, y, z) order, the same numbering as
    ``np.unique(cells, axis=0)``; the cells are packed into one int64 per vertex (mixed radix,
    which keeps that order) so a single 1-D sort does the work.
    """
    p = np.asarray(positions, dtype=np.float64)
    if len(p) == 0:
        return np.zeros(0, dtype=np.int64)
    lo, hi = p.min(axis=0), p.max(axis=0)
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


def _norm3(v: np.ndarray) -> np.ndarray:
    """Row lengths of an (k, 3) array: ``np.linalg.norm(v, axis=1)``, bit for bit (same
    products, summed in the same order), without its temporaries."""
    x, y, z = v[:, 0], v[:, 1], v[:, 2]
    return np.sqrt(x * x + y * y + z * z)


def _cross3(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row cross products of two (k, 3) arrays: ``np.cross(u, v)``, bit for bit."""
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    u0, u1, u2 = u[:, 0], u[:, 1], u[:, 2]
    v0, v1, v2 = v[:, 0], v[:, 1], v[:, 2]
    out[:, 0] = u1 * v2 - u2 * v1
    out[:, 1] = u2 * v0 - u0 * v2
    out[:, 2] = u0 * v1 - u1 * v0
    return out


def _sort_half_edges(key: np.ndarray, key_limit: int) -> tuple[np.ndarray, np.ndarray]:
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


def feature_edges(positions: np.ndarray, indices: np.ndarray,
                  face_materials: np.ndarray | None = None) -> FeatureEdges:
    """Feature edges of a triangle mesh.

    positions : (n, 3) float, indices : (m, 3) integer, face_materials : (m,) integer or None.
    """
    positions = np.asarray(positions, dtype=np.float64)
    indices = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    n = len(positions)
    m = len(indices)
    mats = (np.zeros(m, dtype=np.int64) if face_materials is None
            else np.asarray(face_materials, dtype=np.int64).reshape(-1))

    wid = weld(positions)
    nw = int(wid.max()) + 1 if n else 0
    nw1 = max(nw, 1)
    rep = np.zeros(nw1, dtype=np.int64)
    rep[wid[::-1]] = np.arange(n)[::-1]  # first original vertex of each welded id

    f = wid[indices] if m else np.zeros((0, 3), dtype=np.int64)
    corners = np.take(positions, indices, axis=0)  # (m, 3, 3)
    # Edge vectors: edge[k] runs from corner k to corner k+1.
    edge = [corners[:, (k + 1) % 3] - corners[:, k] for k in range(3)]
    cross = _cross3(edge[0], corners[:, 2] - corners[:, 0])
    area2 = _norm3(cross)
    good = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0]) & (area2 > 0)
    unit_all = np.divide(cross, area2[:, None], out=np.zeros_like(cross),
                         where=area2[:, None] > 0)

    # Smooth normals: face normals weighted by the corner angle, summed over each welded
    # position (angle weighting gives a cube corner the symmetric diagonal). Corner k's sides
    # are edge[k] and -edge[k+2]; each side's length is computed once.
    acc = np.zeros((3, nw1))
    if m:
        elen = [_norm3(e) for e in edge]
        f_cols = np.ascontiguousarray(f.T)
        unit_cols = np.ascontiguousarray(unit_all.T)
        for k in range(3):
            k2 = (k + 2) % 3
            cosk = -np.einsum("ij,ij->i", edge[k], edge[k2]) / np.maximum(elen[k] * elen[k2],
                                                                           1e-300)
            wk = np.arccos(np.clip(cosk, -1.0, 1.0)) * good
            for c in range(3):
                acc[c] += np.bincount(f_cols[k], weights=unit_cols[c] * wk, minlength=nw1)
    acc = acc.T
    length = _norm3(acc)[:, None]
    smooth = np.divide(acc, length, out=np.zeros_like(acc), where=length > 0)
    smooth_normals = np.take(smooth.astype(np.float32), wid, axis=0)

    gi = np.nonzero(good)[0]
    fg = f[gi]
    # Half-edges a -> b of each good face (k-major: all faces' first edges, then second, ...)
    # with the opposite vertex; sorted by undirected edge key, stably, so each edge's faces are
    # contiguous in half-edge order.
    a_all = fg.T.reshape(-1)
    b_all = fg[:, [1, 2, 0]].T.reshape(-1)
    opp_all = fg[:, [2, 0, 1]].T.reshape(-1)
    face_all = np.tile(gi, 3)
    key = np.minimum(a_all, b_all) * nw1 + np.maximum(a_all, b_all)
    order, key = _sort_half_edges(key, nw1 * nw1)
    h = len(key)
    if h:
        is_start = np.empty(h, dtype=bool)
        is_start[0] = True
        np.not_equal(key[1:], key[:-1], out=is_start[1:])
        starts = np.flatnonzero(is_start)
    else:
        is_start = np.zeros(0, dtype=bool)
        starts = np.zeros(0, dtype=np.int64)
    counts = np.diff(np.r_[starts, h])
    a = a_all[order]
    face = face_all[order]

    # Every member after an edge's first half-edge, compared with that first one. Same
    # direction along the edge means opposite winding, so its normal is flipped before
    # comparing (no false 180° creases on badly wound STLs). The first member's angle with
    # itself (~0°) never matters: only angles above MIN_CREASE_ANGLE are kept.
    rest = np.flatnonzero(~is_start)
    rest_first = np.repeat(starts, counts - 1)
    same_dir = a[rest] == a[rest_first]
    face_r, face_f = face[rest], face[rest_first]
    cosang = np.einsum("ij,ij->i", np.take(unit_all, face_r, axis=0),
                       np.take(unit_all, face_f, axis=0))
    np.negative(cosang, out=cosang, where=same_dir)  # == flipping one normal, bit for bit
    np.clip(cosang, -1.0, 1.0, out=cosang)
    angle = np.degrees(np.arccos(cosang))

    multi = np.flatnonzero(counts >= 2)
    max_angle = np.zeros(len(starts))
    mat_differs = np.zeros(len(starts), dtype=bool)
    inconsistent_g = np.zeros(len(starts), dtype=bool)
    if len(multi):
        # Group g's later members sit at [starts[g] - g, ...) in ``rest``.
        at = starts[multi] - multi
        max_angle[multi] = np.maximum.reduceat(angle, at)
        if m and mats.min() != mats.max():
            mat_differs[multi] = np.logical_or.reduceat(mats[face_r] != mats[face_f], at)
        inconsistent_g[multi] = np.logical_or.reduceat(same_dir, at)

    rep32 = rep.astype(np.uint32)
    lo, hi = np.divmod(key[starts], nw1)
    edge_pairs = np.stack([rep32[lo], rep32[hi]], axis=1)
    single = counts == 1
    boundary = edge_pairs[single]
    boundary_opposite = rep32[opp_all[order[starts[single]]]]
    material = edge_pairs[(counts >= 2) & mat_differs]
    ci = np.flatnonzero((counts >= 2) & (max_angle > MIN_CREASE_ANGLE))
    ci = ci[np.argsort(-max_angle[ci], kind="stable")]
    crease = edge_pairs[ci]
    crease_angles = max_angle[ci].astype(np.float32)

    manifold = (counts == 2) & ~inconsistent_g
    s = starts[manifold]
    # Group members s and s+1: (a[s] -> b[s]) in face 0 with opposite opp[s]; the other face
    # runs b[s] -> a[s] with opposite opp[s+1].
    o0, o1 = order[s], order[s + 1]
    adjacency = np.stack([rep32[a_all[o0]], rep32[b_all[o0]], rep32[opp_all[o0]],
                          rep32[opp_all[o1]]], axis=1)

    return FeatureEdges(
        boundary=np.ascontiguousarray(boundary),
        boundary_opposite=boundary_opposite,
        material=np.ascontiguousarray(material),
        crease=np.ascontiguousarray(crease),
        crease_angles=crease_angles,
        adjacency=np.ascontiguousarray(adjacency),
        smooth_normals=smooth_normals,
        welded_vertices=nw,
        inconsistent=int(np.count_nonzero((counts == 2) & inconsistent_g)),
        nonmanifold=int(np.count_nonzero(counts > 2)),
    )


def edges_of(mesh) -> FeatureEdges:
    """Feature edges of a ``renderer.mesh.Mesh``."""
    return feature_edges(mesh.positions, mesh.indices, mesh.face_materials)
