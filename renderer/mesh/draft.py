"""A simplified copy of a big mesh, for draft frames (``quality: "draft"``: frames during a drag).

On a CPU renderer a big mesh's vertex work sets a draft's cost whatever the image size (a
330k-triangle sphere: ~100 ms a frame on llvmpipe at 256² as at 512²), so a draft of a mesh of
more than ``DRAFT_ABOVE`` triangles draws a copy of about ``DRAFT_TRIANGLES``, made by quadric
edge collapse (fast_simplification) over the welded surface of each material on its own, so
that no material spreads into another.

Each corner of the copy takes its normal and vertex colour from one vertex of the original:
of the nearest few of its material, the nearest whose normal faces the same side as the
corner's new triangle (within 60°). So a smooth surface keeps its smooth normals (its bands do
not follow the coarser triangles) and a hard edge stays hard (the split vertex of the right
side). A
textured mesh is not simplified: texture coordinates carried over that way smear across seams,
and its drafts draw the mesh itself. Full frames always do.
"""

import threading

import fast_simplification
import numpy as np
from scipy.spatial import cKDTree

from renderer.mesh import topology
from renderer.mesh._normals import row_ids
from renderer.mesh._types import Mesh
from renderer.render.params import DRAFT_ABOVE, DRAFT_MAX, DRAFT_TRIANGLES

#: original vertices considered for each corner of the copy
_CANDIDATES = 8
#: bumped whenever draft_mesh makes different copies: a copy stored by an older one is not read
COPY_VERSION = 1

# fast_simplification keeps the mesh it works on in module state: one simplification at a time.
_lock = threading.Lock()


def needs_draft(mesh: Mesh) -> bool:
    """Whether a draft of ``mesh`` draws a simplified copy: an untextured mesh of more than
    ``DRAFT_ABOVE`` triangles and at most ``DRAFT_MAX``."""
    # any texture, read or not: the copy's materials cross to the draft process and back
    textured = any(m.texture is not None for m in mesh.materials)
    return DRAFT_ABOVE < mesh.triangles <= DRAFT_MAX and not textured


def draft_mesh(mesh: Mesh, triangles: int = DRAFT_TRIANGLES) -> Mesh:
    """A copy of ``mesh`` with about ``triangles`` triangles (ask ``needs_draft`` first)."""
    ratio = triangles / mesh.triangles
    ids = topology.weld(mesh.positions)  # one id per distinct position: the surface, unsplit
    _, first = np.unique(ids, return_index=True)
    welded = mesh.positions[first].astype(np.float64)
    faces = ids[mesh.indices]
    corners, sources, materials = [], [], []
    for material in np.unique(mesh.face_materials):
        mine = mesh.face_materials == material
        used, local = np.unique(faces[mine], return_inverse=True)
        local = local.reshape(-1, 3).astype(np.int32)
        target = max(int(len(local) * ratio), 4)
        p, f = _simplify(welded[used], local, target)
        c = p[f]  # (k, 3, 3): each new triangle's corners
        unit, area2 = topology.face_normals(c)
        keep = area2 > 0
        c, unit = c[keep], unit[keep]
        corners.append(c.reshape(-1, 3))
        sources.append(_matching_vertex(mesh, mine, c.reshape(-1, 3), np.repeat(unit, 3, 0)))
        materials.append(np.full(len(c), material, dtype=np.uint16))
    position = np.concatenate(corners).astype(np.float32)
    source = np.concatenate(sources)
    # one vertex per distinct (position, source vertex): corners that share both are shared
    first_corner, vertex = row_ids(np.column_stack([position, source.astype(np.float32)]))
    src = source[first_corner]
    return Mesh(
        position[first_corner],
        mesh.normals[src],
        None,
        None if mesh.colors is None else mesh.colors[src],
        vertex.reshape(-1, 3),
        np.concatenate(materials),
        mesh.materials,
        name=mesh.name,
        format=mesh.format,
    )


def _simplify(points: np.ndarray, faces: np.ndarray, target: int):
    """fast_simplification at aggressiveness 2 first: its default 7 leaves folds (62 edges over
    40° on a 330k sphere's 60k-triangle copy, each drawn as a crease line) where 2 leaves none
    in the same time; but 2 may stop short of the target (a cow: 5,772 of 1,500), and then 7
    does it."""
    with _lock:
        for agg in (2.0, 7.0):
            p, f = fast_simplification.simplify(points, faces, target_count=target, agg=agg)
            if len(f) <= target * 1.25:
                break
    return p, f


def _matching_vertex(
    mesh: Mesh, faces_mask: np.ndarray, points: np.ndarray, facing: np.ndarray
) -> np.ndarray:
    """For each point, of the nearest original vertices that the masked faces use, the
    nearest whose normal is within 60° of ``facing`` (the point's new triangle's normal), or
    failing that the closest to it."""
    candidates = np.unique(mesh.indices[faces_mask])
    k = min(_CANDIDATES, len(candidates))
    _, near = cKDTree(mesh.positions[candidates]).query(points, k=k)
    near = candidates[near.reshape(len(points), k)]
    agree = np.einsum("nkc,nc->nk", mesh.normals[near], facing)
    # the nearest that faces the same side (within 60°), else the one that faces it best
    ok = agree >= 0.5
    pick = np.where(ok.any(axis=1), np.argmax(ok, axis=1), np.argmax(agree, axis=1))
    return near[np.arange(len(points)), pick]
