"""Procedural meshes the server offers without an upload. Each is built once and cached.

Normals are analytic (the exact surface normal at each vertex), not averaged from faces, so a
sphere's cel bands are perfect circles. Cached meshes are shared: their arrays are read-only.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from renderer.errors import MeshError
from renderer.mesh import Material, Mesh
from renderer.ramp.color import srgb_to_linear


@dataclass(frozen=True)
class Builtin:
    name: str
    description: str
    build: Callable[[], Mesh]

    def __call__(self) -> Mesh:
        """The cached mesh (so ``BUILTINS[name]()`` works like ``builtin(name)``)."""
        return builtin(self.name)


def _grid_faces(rows: int, cols: int, wrap_cols: bool) -> np.ndarray:
    """Two CCW triangles per cell of a (rows+1) x (cols or cols+1) vertex grid."""
    width = cols if wrap_cols else cols + 1
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = r * width + c
    b = r * width + (c + 1) % width if wrap_cols else a + 1
    d, e = a + width, b + width
    return np.concatenate([np.stack([a, b, e], -1), np.stack([a, e, d], -1)], 1).reshape(-1, 3)


def _outward(positions: np.ndarray, normals: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces wound counter-clockwise seen from where their normals point."""
    p = positions[faces]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    flip = (cross * normals[faces].sum(axis=1)).sum(axis=1) < 0
    return np.where(flip[:, None], faces[:, [0, 2, 1]], faces)


def _mesh(name, positions, normals, faces, uv=None, materials=None, face_materials=None) -> Mesh:
    faces = _outward(np.asarray(positions, float), np.asarray(normals, float), np.asarray(faces))
    mats = materials or [Material("default")]
    fm = np.zeros(len(faces), dtype=np.uint16) if face_materials is None else face_materials
    mesh = Mesh(positions, normals, uv, None, faces, fm, mats, name=name, format="builtin")
    for arr in (mesh.positions, mesh.normals, mesh.indices, mesh.face_materials, mesh.uv):
        if arr is not None:
            arr.flags.writeable = False
    return mesh


def _unit_sphere(theta: np.ndarray, phi: np.ndarray):
    """Grid of unit vectors at polar angles ``theta`` (0 = +y) by azimuths ``phi``, flattened
    row by row, and the (theta, phi) grids they came from."""
    t, p = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(t) * np.cos(p), np.cos(t), -np.sin(t) * np.sin(p)], -1).reshape(-1, 3)
    return n, t, p


def _without_pole_slivers(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``faces`` less the zero-area triangles a latitude grid has where a ring is a pole."""
    p3 = positions[faces]
    area = np.linalg.norm(np.cross(p3[:, 1] - p3[:, 0], p3[:, 2] - p3[:, 0]), axis=1)
    return faces[area > 1e-12]


def sphere(segments: int = 64, rings: int = 32) -> Mesh:
    """UV sphere of radius 1, y up, poles split per segment so uv is continuous."""
    theta = np.linspace(0, np.pi, rings + 1)  # from +y down
    n, t, p = _unit_sphere(theta, np.linspace(0, 2 * np.pi, segments + 1))
    uv = np.stack([p / (2 * np.pi), 1 - t / np.pi], -1).reshape(-1, 2)
    faces = _without_pole_slivers(n, _grid_faces(rings, segments, wrap_cols=False))
    return _mesh("sphere", n, n, faces, uv)


def _tube(curve: np.ndarray, tangent: np.ndarray, radius: float, sides: int, name: str) -> Mesh:
    """A closed tube of ``radius`` around a closed curve, with a parallel-transport frame."""
    count = len(curve)
    t = tangent / np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.empty_like(t)
    ref = np.array([0.0, 0.0, 1.0]) if abs(t[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    normal[0] = np.cross(t[0], np.cross(ref, t[0]))
    normal[0] /= np.linalg.norm(normal[0])
    for i in range(1, count):  # transport: remove the tangent component (count is small)
        v = normal[i - 1] - t[i] * (normal[i - 1] @ t[i])
        normal[i] = v / np.linalg.norm(v)
    binormal = np.cross(t, normal)
    # the frame comes back twisted after one loop: spread the twist along the curve
    twist = np.arctan2(normal[-1] @ binormal[0], normal[-1] @ normal[0])
    angle = (
        np.linspace(0, 2 * np.pi, sides, endpoint=False)[None, :]
        - (twist * np.arange(count) / count)[:, None]
    )
    offs = np.cos(angle)[..., None] * normal[:, None] + np.sin(angle)[..., None] * binormal[:, None]
    positions = (curve[:, None] + radius * offs).reshape(-1, 3)
    normals = offs.reshape(-1, 3)
    # the winding depends on the frame's handedness: _mesh orients the faces outwards
    faces = _grid_faces(count, sides, wrap_cols=True) % (count * sides)
    return _mesh(name, positions, normals, faces)


def torus(major: float = 1.0, minor: float = 0.35, segments: int = 96, sides: int = 48) -> Mesh:
    """Torus around the y axis, exact normals."""
    u = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    v = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    ring = np.stack([np.cos(uu), np.zeros_like(uu), -np.sin(uu)], -1)
    n = np.cos(vv)[..., None] * ring + np.sin(vv)[..., None] * np.array([0.0, 1.0, 0.0])
    positions = (major * ring + minor * n).reshape(-1, 3)
    faces = _grid_faces(segments, sides, wrap_cols=True) % (segments * sides)
    return _mesh("torus", positions, n.reshape(-1, 3), faces)


def knot(p: int = 2, q: int = 3, segments: int = 256, sides: int = 24) -> Mesh:
    """(p, q) torus knot tube — a trefoil by default; normals exact for the tube."""
    s = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    r = 2 + np.cos(q * s)
    curve = np.stack([r * np.cos(p * s), np.sin(q * s), r * np.sin(p * s)], -1) / 3
    dr = -q * np.sin(q * s)
    tangent = np.stack(
        [dr * np.cos(p * s) - r * p * np.sin(p * s), q * np.cos(q * s),
         dr * np.sin(p * s) + r * p * np.cos(p * s)], -1)  # fmt: skip
    return _tube(curve, tangent, 0.13, sides, "knot")


def _box_faces(
    lo, hi, y_splits=()
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Axis-aligned box with hard edges; side faces optionally split at heights ``y_splits``.

    Returns positions, normals, uv, faces, and each face's band index (0 = below the first split).
    """
    pos: list[np.ndarray] = []
    nrm, uvs, faces, band = [], [], [], []
    ys = [lo[1], *y_splits, hi[1]]
    for axis in range(3):
        for sign in (-1.0, 1.0):
            normal = np.zeros(3)
            normal[axis] = sign
            u_axis, v_axis = [(1, 2), (2, 0), (0, 1)][axis]
            if sign < 0:
                u_axis, v_axis = v_axis, u_axis
            us = [lo[u_axis], hi[u_axis]]
            vs = ys if v_axis == 1 else [lo[v_axis], hi[v_axis]]
            if u_axis == 1:  # keep y splits in the direction that is split
                us, vs = ys, vs
            base = len(pos)
            for vi, vv in enumerate(vs):
                for ui, uu in enumerate(us):
                    p = np.zeros(3)
                    p[axis] = hi[axis] if sign > 0 else lo[axis]
                    p[u_axis], p[v_axis] = uu, vv
                    pos.append(p)
                    nrm.append(normal)
                    uvs.append((ui / (len(us) - 1), vi / (len(vs) - 1)))
            w = len(us)
            for vi in range(len(vs) - 1):
                for ui in range(w - 1):
                    a = base + vi * w + ui
                    quad = [(a, a + 1, a + w + 1), (a, a + w + 1, a + w)]
                    for tri in quad:
                        faces.append(tri)
                        centre_y = np.mean([pos[k][1] for k in tri])
                        band.append(int(np.searchsorted(np.asarray(y_splits), centre_y)))
    return np.array(pos), np.array(nrm), np.array(uvs), np.array(faces), np.array(band)


def cube(size: float = 1.0) -> Mesh:
    """Cube of edge ``size`` centred at the origin: 24 vertices, 12 triangles, face normals."""
    h = size / 2
    pos, nrm, uv, faces, _ = _box_faces(np.array([-h] * 3), np.array([h] * 3))
    return _mesh("cube", pos, nrm, faces, uv)


def two_material() -> Mesh:
    """A cube whose upper half is one material (warm) and lower half another (cool).

    The side faces are split at y = 0 and the two halves share those vertices, so the ring of
    edges around the middle is a material line and nothing else (no crease, no boundary).
    """
    pos, nrm, uv, faces, band = _box_faces(np.array([-0.5] * 3), np.array([0.5] * 3), [0.0])
    materials = [
        Material("lower", np.append(srgb_to_linear(np.array([0.25, 0.45, 0.85])), 1.0)),
        Material("upper", np.append(srgb_to_linear(np.array([0.90, 0.35, 0.20])), 1.0)),
    ]
    return _mesh("two_material", pos, nrm, faces, uv, materials, band.astype(np.uint16))


def cylinder(radius: float = 0.5, height: float = 1.5, segments: int = 64) -> Mesh:
    """Capped cylinder along y: smooth sides, hard rims (caps have their own vertices)."""
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([np.cos(a), np.zeros_like(a), -np.sin(a)], -1)
    h = height / 2
    side = np.concatenate([ring * radius + [0, -h, 0], ring * radius + [0, h, 0]])
    side_n = np.concatenate([ring, ring])
    i = np.arange(segments)
    j = (i + 1) % segments
    side_f = np.concatenate(
        [np.stack([i, j, j + segments], 1), np.stack([i, j + segments, i + segments], 1)]
    )
    pos, nrm, faces = [side], [side_n], [side_f]
    base = 2 * segments
    for y, sign in ((h, 1.0), (-h, -1.0)):
        centre = base
        cap = np.concatenate([[[0.0, y, 0.0]], ring * radius + [0, y, 0]])
        pos.append(cap)
        nrm.append(np.tile([0.0, sign, 0.0], (segments + 1, 1)))
        f = np.stack([np.full(segments, centre), centre + 1 + i, centre + 1 + j], 1)
        faces.append(f if sign > 0 else f[:, [0, 2, 1]])
        base += segments + 1
    return _mesh("cylinder", np.concatenate(pos), np.concatenate(nrm), np.concatenate(faces))


def capsule(radius: float = 0.5, height: float = 1.0, segments: int = 48, rings: int = 16) -> Mesh:
    """Cylinder of ``height`` with hemispherical ends along y: smooth everywhere."""
    theta = np.concatenate(
        [np.linspace(0, np.pi / 2, rings + 1), np.linspace(np.pi / 2, np.pi, rings + 1)]
    )
    offset = np.concatenate([np.full(rings + 1, height / 2), np.full(rings + 1, -height / 2)])
    n, _, _ = _unit_sphere(theta, np.linspace(0, 2 * np.pi, segments + 1))
    pos = n * radius + np.repeat(offset, segments + 1)[:, None] * [0, 1, 0]
    faces = _without_pole_slivers(pos, _grid_faces(len(theta) - 1, segments, wrap_cols=False))
    return _mesh("capsule", pos, n, faces)


BUILTINS: dict[str, Builtin] = {
    b.name: b
    for b in [
        Builtin(
            "sphere", "UV sphere, radius 1, analytic normals: the cleanest ramp preview", sphere
        ),
        Builtin("torus", "torus around y (R 1, r 0.35): concave and convex shading", torus),
        Builtin("knot", "trefoil torus knot tube: self-occlusion and silhouettes", knot),
        Builtin("cube", "unit cube, 24 vertices, hard edges: crease lines", cube),
        Builtin(
            "two_material",
            "cube, upper half one material and lower half another: "
            "a material line around the middle",
            two_material,
        ),
        Builtin("cylinder", "capped cylinder along y: smooth sides, hard rims", cylinder),
        Builtin("capsule", "capsule along y: smooth everywhere, no creases", capsule),
    ]
}


def names() -> list[str]:
    return list(BUILTINS)


@functools.cache
def builtin(name: str) -> Mesh:
    """The named built-in mesh (cached: treat it as read-only)."""
    entry = BUILTINS.get(name)
    if entry is None:
        raise MeshError(f"no built-in mesh {name!r}; choose one of {', '.join(BUILTINS)}", "mesh")
    return entry.build()
