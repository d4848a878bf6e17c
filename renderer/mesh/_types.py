"""The plain-array mesh the renderer draws: no trimesh objects, no GL.

Everything here is numpy. ``load`` (in ``renderer.mesh.loader``) builds a :class:`Mesh` from a
file; ``renderer.mesh.builtins`` builds one procedurally. Both go through the same constructor,
which checks shapes and dtypes so the GL code can upload the arrays as they are.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from renderer.errors import MeshError
from renderer.limits import limit
from renderer.mesh.edges import FeatureEdges
from renderer.mesh.topology import bounds

MiB = 1024 * 1024
_EDGE_ARRAYS = (
    "boundary",
    "boundary_opposite",
    "material",
    "crease",
    "crease_angles",
    "adjacency",
    "smooth_normals",
)
# closed_side came later: a cache file without it loads as 0 (never culled), which is safe
_EDGE_COUNTS = ("welded_vertices", "inconsistent", "nonmanifold", "closed_side")


@dataclass(frozen=True)
class MeshLimits:
    """What ``load`` accepts. Over a limit → ``LimitError`` (HTTP 413). Each field is declared
    once here (``renderer/limits.py``): the server's settings and the docs are made from it."""

    max_bytes: int = limit(
        64 * MiB,
        "an upload, and a zip's unpacked total (each member read once, capped while inflating)",
        unit="bytes",
        setting="max_upload_bytes",
    )
    #: counted before trimesh triangulates or expands instances, so a file of huge polygons
    #: or of one mesh on many nodes is refused unparsed. It is also what one render must be
    #: able to draw: the render process needs ~800 bytes a triangle at its first render (a
    #: 1.19M sphere: +958 MiB and 4.4 s; 523k: +357 MiB, 2.9 s, llvmpipe), so 1M keeps any
    #: render's peak under 1 GB and its draw well inside the render timeout. At 5M a mesh was
    #: accepted that no render, draft included, finished in 60 s (+4.5 GB).
    max_triangles: int = limit(
        1_000_000,
        "a mesh's triangles, after polygons fan out (a k-gon is k − 2) and instanced meshes "
        "are counted once a node that draws them, counted from the file before parsing",
        unit="triangles",
    )
    max_vertices: int = limit(
        15_000_000, "a mesh's vertices after splits at creases and seams", unit="vertices"
    )
    max_texture_size: int = limit(
        4096, "a texture side; larger ones are downscaled with a warning", unit="pixels"
    )
    #: checked from the JSON. A file's own data is at most ``max_bytes``; this leaves room for
    #: strided views, not for a 500-byte file that declares 180M vertices (6 GB in trimesh)
    max_accessor_bytes: int = limit(
        256 * MiB,
        "what a glTF's accessors declare (count × element size; data-less and sparse ones "
        "too), read from its JSON before parsing",
        unit="bytes",
    )
    #: a JPEG is decoded reduced when that is enough: 8192² RGBA is 256 MiB for a moment,
    #: before it is scaled down to ``max_texture_size``
    max_texture_pixels: int = limit(
        8192 * 8192, "one texture as decoded, read from its header first", unit="pixels"
    )
    #: four full-size 4096² textures
    max_texture_bytes: int = limit(
        256 * MiB,
        "a mesh's distinct textures as kept (RGBA after downscaling; one image shared by many "
        "materials counts once)",
        unit="bytes",
        ge=0,
    )
    max_load_seconds: float = limit(
        60.0,
        "the whole processing of one upload (unzip, parse, textures, normals), checked "
        "between its steps",
        unit="s",
        setting="upload_timeout_s",
    )


@dataclass(eq=False)
class Material:
    """One surface.

    name : str
    base_color : (4,) float32, linear-light RGBA (MTL ``Kd`` is decoded from sRGB; glTF
        ``baseColorFactor`` is linear already)
    texture : (h, w, 4) uint8 sRGB RGBA or None; rows top-to-bottom as in the image file.
        Materials that use one image share one array (the loader decodes it once): treat it
        as read-only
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
    #: ``renderer.mesh.edges.FeatureEdges`` when already computed (by the loader, beside the
    #: normals, or read from the cache file); derived from the arrays, so not in the hash
    edges: object = field(default=None, repr=False)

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
        lo, hi = bounds(p)

        def farthest(c: np.ndarray) -> float:
            return float(np.sqrt(_distance2(p, c).max()))

        # min keeps the first of equal radii: the box's centre wins a tie
        center, radius = min(
            ((c, farthest(c)) for c in ((lo + hi) / 2, _ritter_center(p))), key=lambda cr: cr[1]
        )
        radius = radius * (1 + 1e-6) + 1e-12
        return center.astype(np.float32), radius

    @property
    def nbytes(self) -> int:
        """What the mesh holds in memory: its arrays, textures and feature edges."""
        total = sum(a.nbytes for a in self._arrays().values())
        if self.edges is not None:
            total += sum(getattr(self.edges, k).nbytes for k in _EDGE_ARRAYS)
        return total + sum(t.nbytes for t in self.textures())

    def textures(self) -> list[np.ndarray]:
        """The distinct texture arrays, in material order (a shared one once)."""
        return list(
            {id(m.texture): m.texture for m in self.materials if m.texture is not None}.values()
        )

    def _texture_refs(self) -> list[int]:
        """Per material: its texture's index in ``textures()``, or -1."""
        ids = {id(t): i for i, t in enumerate(self.textures())}
        return [ids[id(m.texture)] if m.texture is not None else -1 for m in self.materials]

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
            h.update(np.ascontiguousarray(arr).data.cast("B"))  # no copy
        textures = self.textures()
        hashed: set[int] = set()
        for mat, ref in zip(self.materials, self._texture_refs(), strict=True):
            h.update(f"material:{mat.name}\0".encode())
            h.update(mat.base_color.tobytes())
            if ref in hashed:  # a shared texture: its bytes once, then its index
                h.update(f"texture-ref:{ref}\0".encode())
            elif ref >= 0:
                hashed.add(ref)
                h.update(f"texture:{textures[ref].shape}\0".encode())
                h.update(np.ascontiguousarray(textures[ref]).data.cast("B"))
        return h.hexdigest()

    # -- cache files -------------------------------------------------------------------------

    def save_npz(self, path: str | Path | io.IOBase) -> None:
        """Write every array, material and texture to one ``.npz`` (no pickles).

        Each distinct texture is stored once (``texture_<k>``, deflated: 40 materials sharing
        one 4096² image were a 2.7 GB file), and ``material_textures`` says which material
        uses which; the geometry is stored uncompressed, so loading it costs no inflating.
        Feature edges the mesh carries are kept too (``edges_<array>``).
        """
        arrays = dict(self._arrays())
        meta = {
            "version": 2,
            "name": self.name,
            "format": self.format,
            "warnings": self.warnings,
            "materials": [m.name for m in self.materials],
        }
        arrays["material_colors"] = np.stack([m.base_color for m in self.materials])
        arrays["material_textures"] = np.array(self._texture_refs(), dtype=np.int32)
        if self.edges is not None:  # a restart then draws without computing them again
            meta["edges"] = {k: getattr(self.edges, k) for k in _EDGE_COUNTS}
            arrays |= {f"edges_{k}": getattr(self.edges, k) for k in _EDGE_ARRAYS}
        arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
        textures = {f"texture_{k}": t for k, t in enumerate(self.textures())}
        with zipfile.ZipFile(path, "w", allowZip64=True) as archive:
            for name, arr in [*arrays.items(), *textures.items()]:
                compress = name in textures
                archive.compression = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
                archive.compresslevel = 1 if compress else None  # images: fast, still small
                with archive.open(f"{name}.npy", "w", force_zip64=True) as out:
                    np.lib.format.write_array(out, np.asarray(arr), allow_pickle=False)

    @classmethod
    def load_npz(cls, path: str | Path | io.IOBase) -> Mesh:
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(data["meta"].tobytes().decode())
                colors = data["material_colors"]
                names = meta["materials"]
                if "material_textures" in data:
                    refs = data["material_textures"].tolist()
                else:  # version 1: one texture_<i> per material i
                    refs = [i if f"texture_{i}" in data else -1 for i in range(len(names))]
                # read each stored texture once, so materials share it as they did
                textures = {k: data[f"texture_{k}"] for k in set(refs) if k >= 0}
                materials = [
                    Material(name, colors[i], textures.get(refs[i])) for i, name in enumerate(names)
                ]
                edges = None
                if "edges" in meta:
                    arrays = {k: data[f"edges_{k}"] for k in _EDGE_ARRAYS}
                    edges = FeatureEdges(**arrays, **meta["edges"])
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
                    edges=edges,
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


def _distance2(p: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Squared distances of (k, 3) points from ``c``: ``((p - c) ** 2).sum(axis=1)`` bit for
    bit (the same terms summed in the same order), column by column, three times faster."""
    x, y, z = p[:, 0] - c[0], p[:, 1] - c[1], p[:, 2] - c[2]
    return x * x + y * y + z * z


def _ritter_center(p: np.ndarray) -> np.ndarray:
    """Jack Ritter's bounding sphere (Graphics Gems, 1990), grown until it holds every point."""
    x = p[0]
    y = p[np.argmax(_distance2(p, x))]
    z = p[np.argmax(_distance2(p, y))]
    center = (y + z) / 2
    radius = np.linalg.norm(z - y) / 2
    for _ in range(64):
        d2 = _distance2(p, center)
        i = int(np.argmax(d2))
        d = float(np.sqrt(d2[i]))
        if d <= radius:
            break
        new_radius = (radius + d) / 2
        center = center + (p[i] - center) * ((new_radius - radius) / d)
        radius = new_radius
    return center
