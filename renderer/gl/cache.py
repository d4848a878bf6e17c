"""GPU mesh cache: vertex, index and edge buffers (and material textures) per mesh content hash,
bounded by bytes, least recently used first out.

A ramp change never touches this cache: the pipeline rewrites only its 1D table texture.
An upload the driver can't hold (GL_OUT_OF_MEMORY, a texture over its size limit) is a
``GpuAllocationError`` that leaves no buffer or texture behind.
"""

from collections import OrderedDict
from dataclasses import dataclass, field

import moderngl
import numpy as np

from renderer.gl.errors import GpuAllocationError
from renderer.mesh.edges import FeatureEdges, edges_of

GL_SRGB8_ALPHA8 = 0x8C43
DEFAULT_MAX_BYTES = 512 * 1024 * 1024


@dataclass
class GpuMaterial:
    color: np.ndarray  # (4,) float32 linear
    texture: moderngl.Texture | None
    name: str = ""  # the mesh's material name: material_ramps picks ramps by it


@dataclass
class GpuMesh:
    """One mesh on the GPU. ``ranges``: (material index, first index, index count) per
    material, in the triangle index buffer sorted by material."""

    key: str
    buffers: dict[str, moderngl.Buffer]
    ranges: list[tuple[int, int, int]]
    materials: list[GpuMaterial]
    line_ranges: dict[str, tuple[int, int]]  # in the "lines" buffer, counted in vertices
    edges: FeatureEdges
    adjacency_count: int  # 4-index primitives in the "adjacency" buffer
    center: np.ndarray
    radius: float
    triangles: int
    vertices: int
    has_uv: bool
    has_colors: bool
    nbytes: int
    format: str = ""  # the file extension it came from: the camera's "auto" up axis needs it
    vaos: dict[tuple, moderngl.VertexArray] = field(default_factory=dict)

    def crease_range(self, angle: float) -> tuple[int, int]:
        first, _ = self.line_ranges["crease"]
        return first, 2 * self.edges.crease_count(angle)

    def release(self) -> None:
        for vao in self.vaos.values():
            vao.release()
        self.vaos.clear()
        for buf in self.buffers.values():
            buf.release()
        for m in self.materials:
            if m.texture is not None:
                m.texture.release()


class MeshCache:
    """LRU of ``GpuMesh`` by key, holding at most ``max_bytes`` (the newest entry always stays,
    however large)."""

    def __init__(self, ctx: moderngl.Context, max_bytes: int = DEFAULT_MAX_BYTES):
        self.ctx = ctx
        self.max_bytes = int(max_bytes)
        self._entries: OrderedDict[str, GpuMesh] = OrderedDict()
        self.uploads = 0
        self.evictions = 0

    def __contains__(self, key: str) -> bool:
        return key in self._entries

    def __len__(self) -> int:
        return len(self._entries)

    @property
    def nbytes(self) -> int:
        return sum(e.nbytes for e in self._entries.values())

    def keys(self) -> list[str]:
        return list(self._entries)

    def get(self, mesh, key: str | None = None) -> tuple[GpuMesh, bool]:
        """The GPU copy of ``mesh`` (uploading it on a miss) and whether it was uploaded now.
        ``mesh`` may be None when ``key`` is cached."""
        key = key or mesh.content_hash()
        entry = self._entries.get(key)
        if entry is not None:
            self._entries.move_to_end(key)
            return entry, False
        if mesh is None:
            raise KeyError(f"mesh {key!r} is not in the GPU cache")
        entry = upload(self.ctx, mesh, key)
        self.uploads += 1
        self._entries[key] = entry
        self._trim()
        return entry, True

    def _trim(self) -> None:
        while len(self._entries) > 1 and self.nbytes > self.max_bytes:
            _, old = self._entries.popitem(last=False)
            old.release()
            self.evictions += 1

    def clear(self) -> None:
        for e in self._entries.values():
            e.release()
        self._entries.clear()


def upload(ctx: moderngl.Context, mesh, key: str) -> GpuMesh:
    """``mesh``: a ``renderer.mesh.Mesh``, whose constructor checked every array used here."""
    positions = np.ascontiguousarray(mesh.positions, dtype=np.float32)
    normals = np.ascontiguousarray(mesh.normals, dtype=np.float32)
    indices = np.ascontiguousarray(mesh.indices, dtype=np.uint32).reshape(-1, 3)
    n_mat = len(mesh.materials)  # Mesh guarantees at least one
    fm = np.clip(np.asarray(mesh.face_materials, dtype=np.int64), 0, n_mat - 1)

    edges = edges_of(mesh)

    order = np.argsort(fm, kind="stable")
    tri = np.ascontiguousarray(indices[order].reshape(-1))
    counts = np.bincount(fm, minlength=n_mat)
    ranges, first = [], 0
    for mi, c in enumerate(counts):
        if c:
            ranges.append((mi, first * 3, int(c) * 3))
        first += int(c)

    line_parts = {"boundary": edges.boundary, "material": edges.material, "crease": edges.crease}
    line_ranges, off = {}, 0
    for name, arr in line_parts.items():
        line_ranges[name] = (off, 2 * len(arr))
        off += 2 * len(arr)
    lines = np.concatenate([a.reshape(-1) for a in line_parts.values()]).astype(np.uint32)
    # Open-boundary edges are contours too: (v0, v1, a, a) makes the silhouette test pass.
    bnd = edges.boundary
    if len(bnd):
        third = edges.boundary_opposite
        bnd4 = np.c_[bnd, third, third].astype(np.uint32)
    else:
        bnd4 = np.zeros((0, 4), np.uint32)
    adjacency = np.concatenate([edges.adjacency, bnd4]).astype(np.uint32)

    made: list = []  # every GL object so far, released if a later one fails

    def buf(a: np.ndarray) -> moderngl.Buffer:
        # Zero-sized buffers are not allowed; keep a dummy element.
        data = a.tobytes() if a.size else np.zeros(4, np.uint32).tobytes()
        made.append(ctx.buffer(data))
        return made[-1]

    has_uv = mesh.uv is not None
    has_colors = mesh.colors is not None
    materials = []
    tex_bytes = 0
    try:
        buffers = {
            "position": buf(positions),
            "normal": buf(normals),
            "smooth": buf(edges.smooth_normals),
            "triangles": buf(tri),
            "lines": buf(lines),
            "adjacency": buf(adjacency),
        }
        if has_uv:
            buffers["uv"] = buf(np.ascontiguousarray(mesh.uv, dtype=np.float32))
        if has_colors:
            buffers["color"] = buf(np.ascontiguousarray(mesh.colors, dtype=np.float32))
        uploaded: dict[int, moderngl.Texture] = {}  # materials sharing an image share one
        for mat in mesh.materials:
            color = np.asarray(mat.base_color, dtype=np.float32).reshape(4)
            tex = None
            if mat.texture is not None and has_uv:
                tex = uploaded.get(id(mat.texture))
                if tex is None:
                    tex = uploaded[id(mat.texture)] = _texture(ctx, np.asarray(mat.texture))
                    made.append(tex)
                    tex_bytes += int(tex.width * tex.height * 4 * 4 / 3)
            materials.append(GpuMaterial(color, tex, mat.name))
        if ctx.error == "GL_OUT_OF_MEMORY":
            nbytes = sum(b.size for b in buffers.values()) + tex_bytes
            raise GpuAllocationError(
                f"the GPU could not hold the mesh ({nbytes >> 20} MiB of buffers and textures)",
                "mesh",
            )
    except BaseException:
        for o in reversed(made):
            o.release()
        raise

    center, radius = mesh.bounding_sphere()
    return GpuMesh(
        key=key,
        buffers=buffers,
        ranges=ranges,
        materials=materials,
        line_ranges=line_ranges,
        edges=edges,
        adjacency_count=len(adjacency),
        center=np.asarray(center, dtype=np.float64),
        radius=float(radius),
        triangles=len(indices),
        vertices=len(positions),
        has_uv=has_uv,
        has_colors=has_colors,
        nbytes=sum(b.size for b in buffers.values()) + tex_bytes,
        format=mesh.format,
    )


def _texture(ctx: moderngl.Context, image: np.ndarray) -> moderngl.Texture:
    if image.ndim == 2:
        image = np.repeat(image[:, :, None], 3, axis=2)
    if image.shape[2] == 3:
        image = np.concatenate([image, np.full((*image.shape[:2], 1), 255, np.uint8)], axis=2)
    # Image rows arrive top first; GL's t = 0 is the first row uploaded, and UVs follow the
    # OBJ convention (v = 0 at the bottom of the image), so the rows are flipped.
    data = np.ascontiguousarray(image[::-1].astype(np.uint8))
    h, w = data.shape[:2]
    limit = int(ctx.info.get("GL_MAX_TEXTURE_SIZE", 0))
    if limit and max(w, h) > limit:
        raise GpuAllocationError(
            f"a {w}×{h} texture is over this GPU's limit of {limit} pixels a side", "mesh"
        )
    tex = ctx.texture((w, h), 4, data.tobytes(), internal_format=GL_SRGB8_ALPHA8)
    tex.build_mipmaps()
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    tex.repeat_x = tex.repeat_y = True
    return tex
