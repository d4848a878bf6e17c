"""The plain-array mesh the renderer draws: no trimesh objects, no GL.

Everything here is numpy. ``load`` (in ``renderer.mesh.loader``) builds a :class:`Mesh` from a
file; ``renderer.builtins`` builds one procedurally. Both go through the same constructor, which
checks shapes and dtypes so the GL code can upload the arrays as they are.
"""

from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from renderer.errors import MeshError

MiB = 1024 * 1024


@dataclass(frozen=True)
class MeshLimits:
    """What ``load`` accepts. Over a limit → ``LimitError`` (HTTP 413)."""

    max_bytes: int = 64 * MiB  # the upload, and the unpacked total of a zip
    max_triangles: int = 5_000_000
    max_vertices: int = 15_000_000  # after splitting vertices at creases and seams
    max_texture_size: int = 4096  # larger textures are downscaled (with a warning)


@dataclass(eq=False)
class Material:
    """One surface.

    name : str
    base_color : (4,) float32, linear-light RGBA (MTL ``Kd`` is decoded from sRGB; glTF
        ``baseColorFactor`` is linear already)
    texture : (h, w, 4) uint8 sRGB RGBA or None; rows top-to-bottom as in the image file
    """

    name: str
    base_color: np.ndarray = field(default_factory=lambda: np.ones(4, dtype=np.float32))
    texture: np.ndarray | None = None

    def __post_init__(self) -> None:
        color = np.asarray(self.base_color, dtype=np.float32).reshape(-1)
        if color.shape == (3,):
            color = np.append(color, np.float32(1.0))
        if color.shape != (4,) or not np.all(np.isfinite(color)):
            raise MeshError(f"material {self.name!r}: base_color must be 4 finite floats")
        self.base_color = color
        if self.texture is not None:
            tex = np.ascontiguousarray(self.texture, dtype=np.uint8)
            if tex.ndim != 3 or tex.shape[2] != 4 or tex.shape[0] < 1 or tex.shape[1] < 1:
                raise MeshError(f"material {self.name!r}: texture must be (h, w, 4) uint8")
            self.texture = tex


@dataclass(eq=False)
class Mesh:
    """A triangle mesh in one vertex array.

    positions : (n, 3) float32
    normals : (n, 3) float32, unit length
    uv : (n, 2) float32 or None. OpenGL/OBJ convention: v = 0 is the *bottom* row of the
        texture (trimesh flips glTF's top-left origin on load), so sample row ``(1 - v) * h``
        of ``Material.texture`` — or upload the texture bottom row first.
    colors : (n, 4) float32 linear RGBA or None (vertex colours)
    indices : (m, 3) uint32, counter-clockwise front faces
    face_materials : (m,) uint16 indexes ``materials``
    materials : list[Material], at least one
    name, format : str (format is the file extension it came from, or "builtin")
    warnings : list[str], things a user should know (computed normals, dropped faces...)
    """

    positions: np.ndarray
    normals: np.ndarray
    uv: np.ndarray | None
    colors: np.ndarray | None
    indices: np.ndarray
    face_materials: np.ndarray
    materials: list[Material]
    name: str = ""
    format: str = ""
    warnings: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.positions = _array(self.positions, np.float32, (None, 3), "positions")
        n = len(self.positions)
        self.normals = _array(self.normals, np.float32, (n, 3), "normals")
        self.uv = None if self.uv is None else _array(self.uv, np.float32, (n, 2), "uv")
        if self.colors is not None:
            self.colors = _array(self.colors, np.float32, (n, 4), "colors")
        self.indices = _array(self.indices, np.uint32, (None, 3), "indices")
        m = len(self.indices)
        self.face_materials = _array(self.face_materials, np.uint16, (m,), "face_materials")
        if m == 0 or n == 0:
            raise MeshError("the mesh has no triangles")
        if int(self.indices.max()) >= n:
            raise MeshError(f"face index {int(self.indices.max())} out of range ({n} vertices)")
        self.materials = list(self.materials)
        if not self.materials:
            raise MeshError("the mesh needs at least one material")
        if int(self.face_materials.max()) >= len(self.materials):
            raise MeshError("face_materials indexes a material that does not exist")
        self.warnings = list(self.warnings)

    # -- summaries ---------------------------------------------------------------------------

    @property
    def triangles(self) -> int:
        return len(self.indices)

    @property
    def vertices(self) -> int:
        return len(self.positions)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float32: min and max corner."""
        return np.stack([self.positions.min(axis=0), self.positions.max(axis=0)])

    def stats(self) -> dict:
        lo, hi = self.bounds.tolist()
        return {
            "triangles": self.triangles,
            "vertices": self.vertices,
            "bounds": [lo, hi],
            "materials": [m.name for m in self.materials],
            "warnings": list(self.warnings),
        }

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """(center (3,) float32, radius): Ritter's sphere or the box's, whichever is smaller.

        Either contains every vertex (the radius is the true farthest distance from the
        chosen centre, padded by a float32 ulp), so a camera framing it sees the whole mesh.
        """
        p = self.positions.astype(np.float64)
        lo, hi = p.min(axis=0), p.max(axis=0)
        candidates = [(lo + hi) / 2, _ritter_center(p)]
        best = None
        for c in candidates:
            r = float(np.sqrt(((p - c) ** 2).sum(axis=1).max()))
            if best is None or r < best[1]:
                best = (c, r)
        center, radius = best
        radius = radius * (1 + 1e-6) + 1e-12
        return center.astype(np.float32), radius

    @property
    def nbytes(self) -> int:
        total = sum(a.nbytes for a in self._arrays().values())
        return total + sum(m.texture.nbytes for m in self.materials if m.texture is not None)

    def _arrays(self) -> dict[str, np.ndarray]:
        arrays = {
            "positions": self.positions,
            "normals": self.normals,
            "indices": self.indices,
            "face_materials": self.face_materials,
        }
        if self.uv is not None:
            arrays["uv"] = self.uv
        if self.colors is not None:
            arrays["colors"] = self.colors
        return arrays

    def content_hash(self) -> str:
        """sha256 hex of the geometry and materials (not name/format/warnings): the GPU cache key.

        Stable across processes and runs: it hashes dtype, shape and bytes in a fixed order.
        """
        h = hashlib.sha256(b"shade-table mesh v1\0")
        for key, arr in self._arrays().items():
            h.update(f"{key}:{arr.dtype.str}:{arr.shape}\0".encode())
            h.update(np.ascontiguousarray(arr).tobytes())
        for mat in self.materials:
            h.update(f"material:{mat.name}\0".encode())
            h.update(mat.base_color.tobytes())
            if mat.texture is not None:
                h.update(f"texture:{mat.texture.shape}\0".encode())
                h.update(mat.texture.tobytes())
        return h.hexdigest()

    # -- cache files -------------------------------------------------------------------------

    def save_npz(self, path: str | Path | io.IOBase) -> None:
        """Write every array, material and texture to one ``.npz`` (no pickles)."""
        arrays = dict(self._arrays())
        meta = {
            "version": 1,
            "name": self.name,
            "format": self.format,
            "warnings": self.warnings,
            "materials": [m.name for m in self.materials],
        }
        arrays["material_colors"] = np.stack([m.base_color for m in self.materials])
        for i, mat in enumerate(self.materials):
            if mat.texture is not None:
                arrays[f"texture_{i}"] = mat.texture
        arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
        np.savez(path, **arrays)

    @classmethod
    def load_npz(cls, path: str | Path | io.IOBase) -> Mesh:
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(data["meta"].tobytes().decode())
                colors = data["material_colors"]
                materials = [
                    Material(
                        name,
                        colors[i],
                        data.get(f"texture_{i}", None),
                    )
                    for i, name in enumerate(meta["materials"])
                ]
                return cls(
                    positions=data["positions"],
                    normals=data["normals"],
                    uv=data.get("uv", None),
                    colors=data.get("colors", None),
                    indices=data["indices"],
                    face_materials=data["face_materials"],
                    materials=materials,
                    name=meta["name"],
                    format=meta["format"],
                    warnings=meta["warnings"],
                )
        except MeshError:
            raise
        except Exception as exc:  # a truncated or foreign file is bad input, not a crash
            raise MeshError(f"not a shade-table mesh cache: {exc}") from exc


def _array(value, dtype, shape: tuple, name: str) -> np.ndarray:
    arr = np.ascontiguousarray(value, dtype=dtype)
    if arr.ndim != len(shape) or any(
        s is not None and s != a for s, a in zip(shape, arr.shape, strict=True)
    ):
        want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise MeshError(f"{name} must have shape {want}, got {arr.shape}")
    return arr


def _ritter_center(p: np.ndarray) -> np.ndarray:
    """Jack Ritter's bounding sphere (Graphics Gems, 1990), grown until it holds every point."""
    x = p[0]
    y = p[np.argmax(((p - x) ** 2).sum(axis=1))]
    z = p[np.argmax(((p - y) ** 2).sum(axis=1))]
    center = (y + z) / 2
    radius = np.linalg.norm(z - y) / 2
    for _ in range(64):
        d2 = ((p - center) ** 2).sum(axis=1)
        i = int(np.argmax(d2))
        d = float(np.sqrt(d2[i]))
        if d <= radius:
            break
        new_radius = (radius + d) / 2
        center = center + (p[i] - center) * ((new_radius - radius) / d)
        radius = new_radius
    return center
