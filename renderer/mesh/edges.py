"""Feature edges of a triangle mesh: creases, material borders, open boundaries, and the
adjacency the silhouette pass needs. Pure numpy.

Everything is computed on *position-welded* topology (``renderer.mesh.topology``, the same welding
and adjacency the loader's normals use): loaders split a vertex wherever its normal or UV
changes (hard edges, UV seams, STL's three vertices per triangle), and an edge between split
copies is still one edge of the surface. Without welding, every UV seam would be a false
"boundary" and every STL a wireframe.

Edges are returned as pairs of indices into the mesh's *original* vertex array (one
representative per welded position), so the GPU draws them from the mesh's own vertex buffer.
"""

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from renderer.mesh.topology import PARALLEL_FACES, Welded, bounds, norm3, side_by_side, welded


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
    closed_side : int          +1 when every connected piece is closed and wound outwards
                               (a camera outside the mesh sees front faces only, so back
                               faces may be culled), -1 when every piece is wound inwards
                               (front faces may be culled), 0 otherwise (``closed_side``)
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
    closed_side: int = 0

    def crease_count(self, angle: float) -> int:
        """How many of ``crease`` (a prefix) have a dihedral angle strictly above ``angle``."""
        # crease_angles is descending; count entries > angle.
        return int(np.searchsorted(-self.crease_angles, -float(angle), side="left"))

    def creases(self, angle: float) -> np.ndarray:
        return self.crease[: self.crease_count(angle)]

    @property
    def nbytes(self) -> int:
        arrays = (
            self.boundary,
            self.boundary_opposite,
            self.material,
            self.crease,
            self.crease_angles,
            self.adjacency,
            self.smooth_normals,
        )
        return sum(a.nbytes for a in arrays)


# Creases shallower than this are never drawn (any threshold below is treated as this), which
# keeps the crease list of a finely tessellated smooth mesh short.
MIN_CREASE_ANGLE = 1.0


def feature_edges(
    positions: np.ndarray,
    indices: np.ndarray,
    face_materials: np.ndarray | None = None,
    topology: Welded | None = None,
) -> FeatureEdges:
    """Feature edges of a triangle mesh.

    positions : (n, 3) float, indices : (m, 3) integer, face_materials : (m,) integer or None.
    topology : the mesh's ``renderer.mesh.topology.welded`` if it is at hand (the loader's normal
        generation built it), else it is computed here.
    """
    positions = np.asarray(positions, dtype=np.float64)
    indices = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    m = len(indices)
    mats = (
        np.zeros(m, dtype=np.int64)
        if face_materials is None
        else np.asarray(face_materials, dtype=np.int64).reshape(-1)
    )

    t = topology if topology is not None else welded(positions, indices)
    side, edges = side_by_side(
        lambda: closed_side(positions, indices, t),
        lambda: _feature_edges(positions, indices, mats, t),
        m >= PARALLEL_FACES,
    )
    edges.closed_side = side
    return edges


def _feature_edges(positions, indices, mats, t: Welded) -> FeatureEdges:
    n = len(positions)
    m = len(indices)
    wid, nw, f, unit_all, good, he = t.ids, t.count, t.faces, t.unit, t.good, t.half
    nw1 = max(nw, 1)
    rep = np.zeros(nw1, dtype=np.int64)
    rep[wid[::-1]] = np.arange(n)[::-1]  # first original vertex of each welded id

    # Smooth normals: face normals weighted by the corner angle, summed over each welded
    # position.
    acc = np.zeros((3, nw1))
    if m:
        weights = t.angles * good[:, None]
        f_cols = np.ascontiguousarray(f.T)
        unit_cols = np.ascontiguousarray(unit_all.T)
        for k in range(3):
            wk = weights[:, k]
            for c in range(3):
                acc[c] += np.bincount(f_cols[k], weights=unit_cols[c] * wk, minlength=nw1)
    acc = acc.T
    length = norm3(acc)[:, None]
    smooth = np.divide(acc, length, out=np.zeros_like(acc), where=length > 0)
    smooth_normals = np.take(smooth.astype(np.float32), wid, axis=0)

    order, key, is_start, starts, counts = he.order, he.key, he.is_start, he.starts, he.counts
    a = he.start[order]
    face = he.face[order]

    # Every member after an edge's first half-edge, compared with that first one. Same
    # direction along the edge means opposite winding, so its normal is flipped before
    # comparing (no false 180° creases on badly wound STLs). The first member's angle with
    # itself (~0°) never matters: only angles above MIN_CREASE_ANGLE are kept.
    rest = np.flatnonzero(~is_start)
    rest_first = np.repeat(starts, counts - 1)
    same_dir = a[rest] == a[rest_first]
    face_r, face_f = face[rest], face[rest_first]
    cosang = np.einsum(
        "ij,ij->i", np.take(unit_all, face_r, axis=0), np.take(unit_all, face_f, axis=0)
    )
    np.negative(cosang, out=cosang, where=same_dir)  # == flipping one normal, bit for bit
    np.clip(cosang, -1.0, 1.0, out=cosang)
    angle = np.degrees(np.arccos(cosang))

    multi = np.flatnonzero(counts >= 2)
    max_angle = np.zeros(len(starts))
    mat_differs = np.zeros(len(starts), dtype=bool)
    if len(multi):
        # Group g's later members sit at [starts[g] - g, ...) in ``rest``.
        at = starts[multi] - multi
        max_angle[multi] = np.maximum.reduceat(angle, at)
        if m and mats.min() != mats.max():
            mat_differs[multi] = np.logical_or.reduceat(mats[face_r] != mats[face_f], at)

    rep32 = rep.astype(np.uint32)
    lo, hi = np.divmod(key[starts], nw1)
    edge_pairs = np.stack([rep32[lo], rep32[hi]], axis=1)
    single = counts == 1
    boundary = edge_pairs[single]
    boundary_opposite = rep32[he.opposite[order[starts[single]]]]
    material = edge_pairs[(counts >= 2) & mat_differs]
    ci = np.flatnonzero((counts >= 2) & (max_angle > MIN_CREASE_ANGLE))
    ci = ci[np.argsort(-max_angle[ci], kind="stable")]
    crease = edge_pairs[ci]
    crease_angles = max_angle[ci].astype(np.float32)

    # Two-face edges wound consistently: (start -> end) in the first face with its opposite
    # vertex; the second face runs end -> start with its own opposite.
    o0, o1 = he.pairs()
    consistent = he.start[o0] != he.start[o1]
    o0, o1 = o0[consistent], o1[consistent]
    adjacency = np.stack(
        [rep32[he.start[o0]], rep32[he.end[o0]], rep32[he.opposite[o0]], rep32[he.opposite[o1]]],
        axis=1,
    )

    return FeatureEdges(
        boundary=np.ascontiguousarray(boundary),
        boundary_opposite=boundary_opposite,
        material=np.ascontiguousarray(material),
        crease=np.ascontiguousarray(crease),
        crease_angles=crease_angles,
        adjacency=np.ascontiguousarray(adjacency),
        smooth_normals=smooth_normals,
        welded_vertices=nw,
        inconsistent=int(np.count_nonzero(~consistent)),
        nonmanifold=int(np.count_nonzero(counts > 2)),
    )


def closed_side(positions: np.ndarray, indices: np.ndarray, t: Welded) -> int:
    """Which faces a camera outside a mesh can never see: +1 back faces, -1 front faces, 0
    either may show (``FeatureEdges.closed_side``).

    A ray from outside a closed surface enters it first, through a face that faces the ray
    when the surface is wound outwards. That holds piece by piece, so each face-connected
    piece must be closed (every edge between exactly two faces, wound consistently, no
    degenerate face) and its signed volume must have the same sign as every other piece's.
    Closed means closed after welding: a gap welding closes is under a millionth of the
    mesh's diagonal (``renderer.mesh.topology.WELD_TOLERANCE``), far below a pixel at any size
    a render may have.
    """
    he = t.half
    m = len(indices)
    if m == 0 or not t.good.all() or (he.counts != 2).any():  # open, or not a manifold
        return 0
    h0, h1 = he.pairs()
    if (he.start[h0] == he.start[h1]).any():
        return 0
    fa, fb = he.face[h0], he.face[h1]
    graph = coo_matrix((np.ones(len(fa), dtype=np.int8), (fa, fb)), shape=(m, m))
    pieces, piece = connected_components(graph.tocsr(), directed=False)
    # six times each face's signed volume against the box's centre, p0 . ((p1 - p0) x
    # (p2 - p0)) with p0 from there: any point gives a closed piece's volume, a near one
    # cancels least
    lo, hi = bounds(positions)
    p0 = positions[indices[:, 0]] - (lo + hi) / 2
    volume = np.einsum("ij,ij->i", p0, t.unit * t.area2[:, None])
    per_piece = np.bincount(piece, weights=volume, minlength=pieces)
    if (per_piece > 0).all():
        return 1
    if (per_piece < 0).all():
        return -1
    return 0


def edges_of(mesh) -> FeatureEdges:
    """Feature edges of a ``renderer.mesh.Mesh``: the ones it carries (the loader computed them
    beside its normals, or its cache file kept them), else computed now."""
    if getattr(mesh, "edges", None) is not None:
        return mesh.edges
    return feature_edges(mesh.positions, mesh.indices, mesh.face_materials)
