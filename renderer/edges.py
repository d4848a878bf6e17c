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


def weld(positions: np.ndarray, tolerance: float = 1e-6) -> np.ndarray:
    """(n, 3) positions -> (n,) int64 welded id. Positions closer than ``tolerance`` × the
    bounding-box diagonal (on a grid) share an id."""
    p = np.asarray(positions, dtype=np.float64)
    if len(p) == 0:
        return np.zeros(0, dtype=np.int64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    step = max(float(np.linalg.norm(hi - lo)) * tolerance, 1e-30)
    q = np.round((p - lo) / step).astype(np.int64)
    _, inverse = np.unique(q, axis=0, return_inverse=True)
    return inverse.reshape(-1).astype(np.int64)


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
    rep = np.zeros(max(nw, 1), dtype=np.int64)
    rep[wid[::-1]] = np.arange(n)[::-1]  # first original vertex of each welded id

    f = wid[indices] if m else np.zeros((0, 3), dtype=np.int64)
    cross = np.cross(positions[indices[:, 1]] - positions[indices[:, 0]],
                     positions[indices[:, 2]] - positions[indices[:, 0]]) if m else np.zeros((0, 3))
    area2 = np.linalg.norm(cross, axis=1)
    good = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0]) & (area2 > 0)

    # Smooth normals: face normals weighted by the corner angle, summed over each welded
    # position (angle weighting gives a cube corner the symmetric diagonal).
    acc = np.zeros((max(nw, 1), 3))
    if m:
        unit_all = np.divide(cross, area2[:, None], out=np.zeros_like(cross),
                             where=area2[:, None] > 0)
        corners = positions[indices]
        for k in range(3):
            e1 = corners[:, (k + 1) % 3] - corners[:, k]
            e2 = corners[:, (k + 2) % 3] - corners[:, k]
            cosk = np.einsum("ij,ij->i", e1, e2) / np.maximum(
                np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), 1e-300)
            wk = np.arccos(np.clip(cosk, -1.0, 1.0)) * good
            for c in range(3):
                acc[:, c] += np.bincount(f[:, k], weights=unit_all[:, c] * wk,
                                         minlength=max(nw, 1))
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    smooth = np.divide(acc, length, out=np.zeros_like(acc), where=length > 0)
    smooth_normals = smooth[wid].astype(np.float32) if n else np.zeros((0, 3), np.float32)

    gi = np.nonzero(good)[0]
    fg = f[gi]
    unit = cross[gi] / area2[gi, None]
    # Half-edges (a -> b) of each good face with the opposite vertex.
    a = np.concatenate([fg[:, 0], fg[:, 1], fg[:, 2]])
    b = np.concatenate([fg[:, 1], fg[:, 2], fg[:, 0]])
    opp = np.concatenate([fg[:, 2], fg[:, 0], fg[:, 1]])
    face = np.concatenate([gi, gi, gi])
    normal = np.concatenate([unit, unit, unit])
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    key = lo * max(nw, 1) + hi
    order = np.argsort(key, kind="stable")
    key, a, b, opp, face, normal, lo, hi = (x[order] for x in (key, a, b, opp, face, normal,
                                                                lo, hi))
    starts = np.r_[0, np.nonzero(np.diff(key))[0] + 1] if len(key) else np.zeros(0, dtype=np.int64)
    counts = np.diff(np.r_[starts, len(key)])
    group = np.repeat(np.arange(len(starts)), counts)
    first = starts[group]

    # Against the group's first face: same direction along the edge means opposite winding,
    # so its normal is flipped before comparing (no false 180° creases on badly wound STLs).
    same_dir = a == a[first]
    flip = np.where(same_dir & (np.arange(len(a)) != first), -1.0, 1.0)
    cosang = np.clip(np.einsum("ij,ij->i", normal * flip[:, None], normal[first]), -1.0, 1.0)
    angle = np.degrees(np.arccos(cosang))
    if len(starts):
        max_angle = np.maximum.reduceat(angle, starts)
        mat = mats[face]
        mat_differs = np.maximum.reduceat((mat != mat[first]).astype(np.int8), starts) > 0
        inconsistent_g = np.maximum.reduceat((same_dir & (np.arange(len(a)) != first))
                                             .astype(np.int8), starts) > 0
    else:
        max_angle = np.zeros(0)
        mat_differs = inconsistent_g = np.zeros(0, dtype=bool)

    edge_pairs = np.c_[rep[lo[starts]], rep[hi[starts]]].astype(np.uint32) if len(starts) \
        else np.zeros((0, 2), np.uint32)
    boundary = edge_pairs[counts == 1]
    boundary_opposite = rep[opp[starts[counts == 1]]].astype(np.uint32) if len(starts) \
        else np.zeros(0, np.uint32)
    material = edge_pairs[(counts >= 2) & mat_differs]
    is_crease = (counts >= 2) & (max_angle > MIN_CREASE_ANGLE)
    ci = np.nonzero(is_crease)[0]
    ci = ci[np.argsort(-max_angle[ci], kind="stable")]
    crease = edge_pairs[ci]
    crease_angles = max_angle[ci].astype(np.float32)

    manifold = (counts == 2) & ~inconsistent_g
    s = starts[manifold]
    # Group members s and s+1: (a[s] -> b[s]) in face 0 with opposite opp[s]; the other face
    # runs b[s] -> a[s] with opposite opp[s+1].
    adjacency = np.c_[rep[a[s]], rep[b[s]], rep[opp[s]], rep[opp[s + 1]]].astype(np.uint32) \
        if len(s) else np.zeros((0, 4), np.uint32)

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
