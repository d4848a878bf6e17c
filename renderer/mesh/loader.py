"""``load``: any supported mesh file → :class:`Mesh`, through trimesh, refusing bad input.

Pipeline: read bytes (size limit) → unpack a zip (picking the model inside) → check header
counts (``_guards``) → trimesh (``process=False``: keep the file's vertices, normals and seams;
a binary STL is read straight into arrays instead, ``_binary_stl``)
→ walk the scene graph, one instance per node with its world transform → per geometry: check
indices and positions, drop zero-area triangles, keep or compute normals → one combined array.

Every refusal names the file, the element and the problem in words (``_gltf``, ``_guards``,
``_diagnose``); anything else trimesh or numpy raises becomes "could not read <file> as
<format>", without the library's text. The whole load runs under ``limits.max_load_seconds``.
"""

from __future__ import annotations

import io
import posixpath
import warnings
from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from renderer.errors import LimitError, MeshError, ShadeTableError, UnsupportedFormatError
from renderer.mesh._diagnose import bad_face_index
from renderer.mesh._face_colors import (
    off_face_colors,
    per_triangle,
    ply_face_lengths,
    split_corners,
)
from renderer.mesh._gltf import check_gltf, gltf_json
from renderer.mesh._guards import Deadline, check_counts
from renderer.mesh._normals import split
from renderer.mesh._resolve import ContainedResolver, Reads, directory_resolver
from renderer.mesh._textures import Textures
from renderer.mesh._types import Material, Mesh, MeshLimits
from renderer.mesh._zip import extension, unzip
from renderer.mesh.edges import feature_edges
from renderer.mesh.topology import Welded, bounds, face_corners, face_normals
from renderer.ramp.color import srgb_to_linear

#: extension → the name used in messages
FORMAT_NAMES = {
    "obj": "OBJ",
    "gltf": "glTF",
    "glb": "GLB",
    "stl": "STL",
    "ply": "PLY",
    "off": "OFF",
    "zip": "zip",
}
#: smoothing angle (degrees): where normals are computed, edges with a dihedral angle above it
#: get split normals (hard edges); the default crease-line threshold has the same value
DEFAULT_SMOOTHING_ANGLE = 40.0
#: glTF says a primitive without NORMAL gets flat normals; 1° keeps coplanar faces welded
_FLAT_ANGLE = 1.0
_DEFAULT_LIMITS = MeshLimits()


def load(
    source: bytes | str | Path,
    filename: str | None = None,
    limits: MeshLimits = _DEFAULT_LIMITS,
    resolver=None,
    *,
    smoothing_angle: float = DEFAULT_SMOOTHING_ANGLE,
) -> Mesh:
    """Load a mesh file.

    source : the file's bytes, or a path (``str``/``Path``). For bytes, ``filename`` gives the
        format by its extension (a zip is also recognised by its magic number).
    resolver : where referenced files come from. ``None``: beside a path, never climbing out of
        its folder (but nowhere when ``filename`` names a different file: then the path is
        storage, e.g. an upload saved under its hash), inside the zip for a zip, nowhere for
        bare bytes. Or a mapping
        ``{relative name: bytes}`` (e.g. the other files of a multi-file upload), or any
        ``trimesh.resolvers.Resolver``.
    smoothing_angle : degrees; where the file has no normals, edges sharper than this get split
        normals (hard edges), the rest are smoothed.

    Raises ``UnsupportedFormatError`` (unknown extension), ``LimitError`` (over ``limits``),
    ``MeshError`` (anything else wrong with the file).
    """
    deadline = Deadline(limits.max_load_seconds)
    data, name, resolver = _read(source, filename, limits, resolver, deadline)
    shown = posixpath.basename(name.replace("\\", "/"))
    try:
        ext = extension(name)
        if ext == "zip" or data[:4] == b"PK\x03\x04":
            data, name, resolver = unzip(data, name, limits, deadline)
            shown = f"{shown}/{name}" if shown else name
            ext = extension(name)
        if ext not in FORMAT_NAMES or ext == "zip":
            known = ", ".join(f".{e}" for e in FORMAT_NAMES)
            raise UnsupportedFormatError(
                f"{name!r}: unsupported mesh format {('.' + ext) if ext else '(no extension)'}"
                f"; use one of {known}",
                "file",
            )
        fmt = FORMAT_NAMES[ext]
        if not data.strip():
            raise MeshError(f"{fmt}: the file is empty", "file")
        check_counts(data, ext, limits)
        if ext in ("gltf", "glb"):
            doc, bin_chunk = gltf_json(data, ext)
            check_gltf(doc, fmt, limits, bin_chunk)
        deadline.check()
        with _in_words(data, ext, fmt, shown):
            soup = _binary_stl(data) if ext == "stl" else None
            if soup is not None:  # straight into arrays: nothing in it for trimesh to resolve
                base = posixpath.basename(name)
                instances = [(soup, np.eye(4), base)]
                return _build(instances, {}, ext, fmt, base, limits, smoothing_angle, [], deadline)
            scene, notes = _trimesh_load(data, ext, fmt, resolver)
            reads = getattr(resolver, "reads", None)
            if reads is not None and reads.limit_error is not None:
                raise reads.limit_error  # trimesh swallowed it (a texture reference)
            if ext == "off":
                _attach_off_face_colors(scene, data)
            warnings_out = list(notes)
            missing = getattr(resolver, "missing", [])
            warnings_out += [f"referenced file {m!r} was not found" for m in missing]
            if reads is not None:
                warnings_out += [f"referenced file ignored: {u}" for u in reads.unreadable]
            deadline.check()
            base = posixpath.basename(name)
            return _assemble(scene, ext, fmt, base, limits, smoothing_angle, warnings_out, deadline)
    except ShadeTableError as exc:
        raise _in_file(exc, shown) from exc


@contextmanager
def _in_words(data: bytes, ext: str, fmt: str, shown: str):
    """Whatever trimesh or numpy raise past the checks, as a MeshError without their text."""
    try:
        yield
    except ShadeTableError:
        raise
    except MemoryError as exc:
        raise LimitError(f"{fmt}: the file needs more memory than is available", "file") from exc
    except Exception as exc:  # trimesh raises anything: ValueError, TypeError, KeyError...
        where = bad_face_index(data, ext)
        if where is not None:
            raise MeshError(f"{fmt}: {where}", "file") from exc
        raise MeshError(f"{fmt}: could not read {shown or 'the file'} as {fmt}", "file") from exc


def _in_file(exc: ShadeTableError, shown: str) -> ShadeTableError:
    """``exc`` with the file's name after its format ("OBJ: cow.obj: face 3 ...")."""
    if not shown or shown in exc.message:
        return exc
    fmt, sep, rest = exc.message.partition(": ")
    if sep and fmt in FORMAT_NAMES.values():
        message = f"{fmt}: {shown}: {rest}"
    else:
        message = f"{shown}: {exc.message}"
    return type(exc)(message, exc.field)


# -- input ----------------------------------------------------------------------------------


def _read(source, filename, limits: MeshLimits, resolver, deadline: Deadline):
    reads = Reads(limits.max_bytes, deadline)
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
        name = filename or ""
        if len(data) > limits.max_bytes:
            raise LimitError(
                f"the file is {len(data):,} bytes, over the limit of {limits.max_bytes:,}", "file"
            )
        base = posixpath.dirname(name.replace("\\", "/"))
        if resolver is None or isinstance(resolver, Mapping):
            # bare bytes reference nothing: an empty resolver records what they asked for
            resolver = ContainedResolver(resolver or {}, base, reads=reads)
        return data, name, resolver
    if not isinstance(source, (str, Path)):
        raise MeshError(f"cannot load a mesh from {type(source).__name__}", "file")
    path = Path(source)
    try:
        size = path.stat().st_size
        if size > limits.max_bytes:
            raise LimitError(
                f"{path.name} is {size:,} bytes, over the limit of {limits.max_bytes:,}", "file"
            )
        data = path.read_bytes()
    except OSError as exc:
        raise MeshError(f"cannot read {path.name}: {exc.strerror or exc}", "file") from exc
    if resolver is None and filename and posixpath.basename(filename) != path.name:
        # a stored upload (named by its hash): what lies beside it belongs to others
        resolver = ContainedResolver({}, "", reads=reads)
    elif resolver is None:
        resolver = directory_resolver(path.parent, reads)
    elif isinstance(resolver, Mapping):
        resolver = ContainedResolver(resolver, "", reads=reads)
    return data, filename or path.name, resolver


# -- trimesh ----------------------------------------------------------------------------------


def _trimesh_load(data: bytes, ext: str, fmt: str, resolver):
    import trimesh

    notes: list[str] = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            scene = trimesh.load(
                io.BytesIO(data), file_type=ext, resolver=resolver, process=False, force="scene"
            )
    except (ShadeTableError, MemoryError):
        raise
    except Exception as exc:  # the caller puts the rest in words (``_in_words``)
        missing = getattr(resolver, "missing", [])
        if missing:
            raise MeshError(
                f"{fmt}: the referenced file {missing[0]!r} was not found (upload a .zip "
                f"holding the model and its files{', or a .glb' if ext == 'gltf' else ''})",
                "file",
            ) from exc
        raise
    for w in caught:
        if not issubclass(w.category, DeprecationWarning):
            text = f"trimesh: {w.message}"
            if text not in notes:
                notes.append(text)
    return scene, notes


@dataclass
class _Part:
    positions: np.ndarray  # (n, 3) float64, world space
    normals: np.ndarray  # (n, 3) float64
    uv: np.ndarray | None
    colors: np.ndarray | None  # linear float
    faces: np.ndarray  # (m, 3) int64
    material: int
    #: the welded topology normal generation built, when the positions are float32 values (so
    #: it is the topology of the Mesh's own positions): feature edges from it, for free
    welded: Welded | None = None


@dataclass
class _Soup:
    """A binary STL as the arrays ``_part`` reads from a trimesh geometry: every triangle its
    own three vertices, no visual."""

    vertices: np.ndarray  # (3m, 3) float32
    faces: np.ndarray  # (m, 3) int64
    visual: None = None


def _binary_stl(data: bytes) -> _Soup | None:
    """The triangles of a binary STL, or None when the size doesn't match the header's count
    (then it is ASCII: trimesh's rule, which reads binary only on an exact match)."""
    if len(data) < 84:
        return None
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    if len(data) - 84 != count * 50:
        return None
    record = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])
    blob = np.frombuffer(data, dtype=record, count=count, offset=84)
    vertices = blob["vertices"].reshape(-1, 3)
    return _Soup(vertices, np.arange(len(vertices), dtype=np.int64).reshape(-1, 3))


def _assemble(scene, ext, fmt, name, limits, smoothing_angle, notes, deadline=None) -> Mesh:
    import trimesh

    instances = []
    others: dict[str, int] = {}
    graph = scene.graph
    nodes = list(graph.nodes_geometry)
    for node in nodes:
        transform, geom_name = graph[node]
        geom = scene.geometry.get(geom_name)
        if isinstance(geom, trimesh.Trimesh):
            instances.append((geom, np.asarray(transform, dtype=np.float64), str(geom_name)))
        elif geom is not None:
            kind = type(geom).__name__
            others[kind] = others.get(kind, 0) + 1
    if not nodes:  # a loader that left the graph empty: take geometry as it is
        for geom_name, geom in scene.geometry.items():
            if isinstance(geom, trimesh.Trimesh):
                instances.append((geom, np.eye(4), str(geom_name)))
    return _build(instances, others, ext, fmt, name, limits, smoothing_angle, notes, deadline)


def _build(instances, others, ext, fmt, name, limits, smoothing_angle, notes, deadline) -> Mesh:
    """One Mesh from (geometry, world transform, name) instances; ``others``: counts of the
    kinds of geometry that are not triangles."""
    total = sum(len(g.faces) for g, _, _ in instances)
    if total == 0:
        if others.get("PointCloud"):
            raise MeshError(
                f"{fmt}: the file holds only points (a point cloud), no triangles", "file"
            )
        if any(k.startswith("Path") for k in others):
            raise MeshError(f"{fmt}: the file holds only lines, no triangles", "file")
        raise MeshError(f"{fmt}: the file holds no triangles", "file")
    if total > limits.max_triangles:
        raise LimitError(
            f"{fmt}: {total:,} triangles is over the limit of {limits.max_triangles:,}", "file"
        )
    if others:
        kinds = ", ".join(f"{v} {k}" for k, v in sorted(others.items()))
        notes.append(f"ignored geometry that is not triangles: {kinds}")

    run = _Run(ext, fmt, limits, smoothing_angle, notes, Textures(fmt, limits, notes, deadline))
    counters = run.counters
    parts = []
    for geom, transform, geom_name in instances:
        if deadline is not None:
            deadline.check()
        part = _part(geom, transform, geom_name, run)
        if part is not None:
            parts.append(part)
    if not parts:
        raise MeshError(
            f"{fmt}: all {counters['degenerate']:,} triangles are degenerate (zero area)", "file"
        )
    if counters["degenerate"]:
        notes.append(f"removed {counters['degenerate']:,} degenerate (zero-area) triangles")
    if counters["bad_normals"]:
        notes.append(
            f"{counters['bad_normals']:,} normals in the file were zero or not finite: "
            "computed normals for those parts instead"
        )
    if counters["computed"]:
        if ext in ("gltf", "glb"):
            notes.append("no normals in the file: computed flat normals (as glTF specifies)")
        else:
            notes.append(
                f"no normals in the file: computed smooth normals, split at edges sharper "
                f"than the smoothing angle ({smoothing_angle:g}°)"
            )
    if counters["winding"]:
        notes.append(
            f"inconsistent winding: {counters['winding']:,} edges join faces that face "
            "opposite ways (some faces may be inside out)"
        )
    if counters["bad_uv"]:
        notes.append(f"{counters['bad_uv']:,} texture coordinates were not finite: set to 0")
    return _combine(parts, run.materials, name, ext, limits, notes)


def _cached(geom, key):
    """A value the loader handed trimesh (e.g. the file's normals), without computing one."""
    cache = getattr(getattr(geom, "_cache", None), "cache", None)
    return None if cache is None else cache.get(key)


@dataclass
class _Run:
    """What every geometry of one load shares: the file's kind and the caller's settings, and
    what the parts add up to (problem counts, notes, the materials met so far)."""

    ext: str
    fmt: str
    limits: MeshLimits
    smoothing_angle: float
    notes: list[str]
    #: decodes each distinct image once; materials using one share its array
    textures: Textures
    counters: dict[str, int] = field(
        default_factory=lambda: dict.fromkeys(
            ("degenerate", "computed", "bad_normals", "winding", "bad_uv"), 0
        )
    )
    materials: list[Material] = field(default_factory=list)
    #: id() of the trimesh material (0 for none) -> index in ``materials``: instances of one
    #: geometry share their material object, so they share one Material
    material_ids: dict[int, int] = field(default_factory=dict)

    def material_index(self, material) -> int:
        key = id(material) if material is not None else 0
        if key not in self.material_ids:
            self.material_ids[key] = len(self.materials)
            self.materials.append(_material(material, len(self.materials), self.textures))
        return self.material_ids[key]


def _used(count: int, faces: np.ndarray) -> np.ndarray:
    """(count,) bool: which vertices some triangle uses."""
    used = np.zeros(count, dtype=bool)
    used[faces] = True
    return used


def _part(geom, transform, geom_name, run: _Run) -> _Part | None:
    ext, fmt, counters, notes = run.ext, run.fmt, run.counters, run.notes
    positions = np.asarray(geom.vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(geom.faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        return None
    n = len(positions)
    if faces.min() < 0 or faces.max() >= n:
        row = int(np.flatnonzero(((faces < 0) | (faces >= n)).any(axis=1))[0])
        bad = next(int(i) for i in faces[row] if not 0 <= i < n)
        raise MeshError(
            f"{fmt}: triangle {row:,} of {geom_name!r}: face index {bad} is out of range "
            f"({geom_name!r} has {n:,} vertices)",
            "file",
        )
    normals = _cached(geom, "vertex_normals")
    normals = None if normals is None else np.asarray(normals, dtype=np.float64)
    if normals is not None and normals.shape != positions.shape:
        normals = None
    uv, colors, material = _visual(geom, ext, notes)
    if uv is not None and len(uv) != n:
        notes.append(f"{geom_name!r}: texture coordinates don't match the vertices; ignored")
        uv = None
    if colors is not None and len(colors) != n:
        colors = None
    if getattr(geom.visual, "kind", None) == "face":
        positions, normals, uv, colors, faces = _face_colors_on_corners(
            geom, ext, positions, normals, uv, faces, notes
        )
        n = len(positions)

    # world transform: positions by the matrix, normals by its inverse transpose
    if not np.allclose(transform, np.eye(4)):
        m3, t = transform[:3, :3], transform[:3, 3]
        with np.errstate(invalid="ignore", over="ignore"):  # inf * 0 is caught just below
            positions = positions @ m3.T + t
        if normals is not None:
            try:
                normals = normals @ np.linalg.inv(m3)
            except np.linalg.LinAlgError:
                normals = None
        if np.linalg.det(m3) < 0:  # a mirror turns the triangles inside out
            faces = faces[:, [0, 2, 1]]

    with np.errstate(over="ignore", invalid="ignore"):
        as32 = positions.astype(np.float32)
    finite = np.isfinite(as32).all(axis=1)
    if not finite.all():
        bad = int((_used(n, faces) & ~finite).sum())
        if bad:
            raise MeshError(
                f"{fmt}: {bad:,} vertex positions are not finite (NaN or infinity)", "file"
            )
    if uv is not None and not np.isfinite(uv).all():
        counters["bad_uv"] += int((~np.isfinite(uv)).any(axis=1).sum())
        uv = np.where(np.isfinite(uv), uv, 0.0)

    # zero-area triangles draw nothing and poison normals and edge adjacency: drop them
    corners = face_corners(positions, faces)
    unit, doubled_area = face_normals(corners)
    lo, hi = bounds(corners.reshape(-1, 3))
    scale = float(np.abs(hi - lo).max())
    keep = doubled_area > (scale * scale) * 1e-14
    if not keep.all():
        counters["degenerate"] += int((~keep).sum())
        faces, corners, unit, doubled_area = (a[keep] for a in (faces, corners, unit, doubled_area))
        if len(faces) == 0:
            return None

    if normals is not None:
        length = np.linalg.norm(normals, axis=1)
        bad = _used(n, faces) & ~(np.isfinite(length) & (length > 1e-8))
        if bad.any():
            counters["bad_normals"] += int(bad.sum())
            normals = None
        else:
            normals = normals / np.where(length > 0, length, 1.0)[:, None]

    welded: Welded | None = None
    if normals is None:
        counters["computed"] += 1
        attrs = [a for a in (uv, colors) if a is not None]
        angle = _FLAT_ANGLE if ext in ("gltf", "glb") else run.smoothing_angle
        s = split(positions, faces, attrs, angle, (corners, unit, doubled_area))
        positions, normals, attrs, faces = s.positions, s.normals, s.attributes, s.faces
        counters["winding"] += s.inconsistent
        if np.array_equal(positions.astype(np.float32), positions):
            welded = s.welded
        it = iter(attrs)
        uv = next(it) if uv is not None else None
        colors = next(it) if colors is not None else None
    else:
        # drop vertices no triangle uses, so bounds and framing describe what is drawn
        used = _used(len(positions), faces)
        if not used.all():
            remap = np.cumsum(used) - 1
            faces = remap[faces]
            positions, normals = positions[used], normals[used]
            uv = None if uv is None else uv[used]
            colors = None if colors is None else colors[used]

    return _Part(positions, normals, uv, colors, faces, run.material_index(material), welded)


def _visual(geom, ext, notes):
    """(uv (n, 2) float64 | None, colours (n, 4) linear | None, trimesh material | None)."""
    visual = geom.visual
    kind = getattr(visual, "kind", None)
    uv = colors = material = None
    if kind == "texture" or hasattr(visual, "uv"):
        raw_uv = getattr(visual, "uv", None)
        if raw_uv is not None and len(raw_uv):
            uv = np.asarray(raw_uv, dtype=np.float64).reshape(-1, 2)
        material = getattr(visual, "material", None)
        if _is_placeholder(material, ext):
            material = None
        raw = getattr(visual, "vertex_attributes", {}).get("color")
        if raw is None:
            raw = getattr(geom, "vertex_attributes", {}).get("color")
        if raw is not None:
            colors = _colors(raw, ext)
    elif kind == "vertex":
        colors = _colors(visual.vertex_colors, ext)
    return uv, colors, material


def _attach_off_face_colors(scene, data: bytes) -> None:
    """trimesh reads no colours from OFF: give its geometry the file's face colours."""
    import trimesh

    meshes = [g for g in scene.geometry.values() if isinstance(g, trimesh.Trimesh)]
    found = off_face_colors(data, len(meshes[0].faces)) if len(meshes) == 1 else None
    if found is not None:
        colors = per_triangle(*found, len(meshes[0].faces))
        if colors is not None:
            meshes[0].visual = trimesh.visual.ColorVisuals(meshes[0], face_colors=colors)


def _face_colors_on_corners(geom, ext, positions, normals, uv, faces, notes):
    """Per-face colours onto each face's own corners (``_face_colors``).

    Returns (positions, normals, uv, colours, faces) over the new vertices.
    """
    lengths = ply_face_lengths(geom) if ext == "ply" else None
    raw = per_triangle(np.asarray(geom.visual.face_colors), lengths, len(faces))
    if raw is None:
        notes.append("face colours don't line up with the triangles: ignored")
        return positions, normals, uv, None, faces
    source, faces, corner_colors = split_corners(faces, raw)
    return (
        positions[source],
        None if normals is None else normals[source],
        None if uv is None else uv[source],
        _colors(corner_colors, ext),
        faces,
    )


def _is_placeholder(material, ext) -> bool:
    """trimesh invents a grey 'material_0' for an OBJ whose MTL is missing; that is no material."""
    if material is None:
        return True
    if ext == "obj" and type(material).__name__ == "SimpleMaterial":
        return not getattr(material, "kwargs", None) and getattr(material, "_name", None) is None
    return False


def _colors(raw, ext) -> np.ndarray | None:
    arr = np.asarray(raw)
    if arr.ndim != 2 or arr.shape[1] not in (3, 4) or len(arr) == 0:
        return None
    scale = 255.0 if arr.dtype.kind in "ui" else 1.0
    c = arr.astype(np.float64) / scale
    if c.shape[1] == 3:
        c = np.hstack([c, np.ones((len(c), 1))])
    c = np.clip(np.nan_to_num(c, nan=1.0), 0.0, 1.0)
    if ext not in ("gltf", "glb"):  # glTF COLOR_0 is linear; OBJ/PLY/OFF colours are display sRGB
        c[:, :3] = srgb_to_linear(c[:, :3])
    return c


def _material(material, index, textures: Textures) -> Material:
    if material is None:
        return Material("default", np.ones(4, dtype=np.float32), None)
    name = str(getattr(material, "name", None) or f"material_{index}")
    kind = type(material).__name__
    color = np.ones(4)
    image = None
    if kind == "PBRMaterial":
        factor = material.baseColorFactor  # trimesh keeps it as uint8, linear (glTF)
        if factor is not None:
            color = np.asarray(factor, dtype=np.float64).reshape(-1)[:4] / 255.0
        image = material.baseColorTexture
    elif kind == "SimpleMaterial":
        kw = {k.lower(): v for k, v in (getattr(material, "kwargs", None) or {}).items()}
        kd = _floats(kw.get("kd"))
        if kd is not None and len(kd) >= 3:
            color[:3] = srgb_to_linear(np.clip(kd[:3], 0.0, 1.0))
        alpha = _floats(kw.get("d"))
        tr = _floats(kw.get("tr"))
        if alpha is not None and len(alpha):
            color[3] = np.clip(alpha[0], 0.0, 1.0)
        elif tr is not None and len(tr):
            color[3] = np.clip(1.0 - tr[0], 0.0, 1.0)
        image = getattr(material, "image", None)
    texture = textures.get(image, name) if image is not None else None
    return Material(name, color.astype(np.float32), texture)


def _floats(value) -> np.ndarray | None:
    if value is None:
        return None
    try:
        return np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        return None


def _combine(parts: list[_Part], materials, name, ext, limits, notes) -> Mesh:
    counts = [len(p.positions) for p in parts]
    n = sum(counts)
    m = sum(len(p.faces) for p in parts)
    if m > limits.max_triangles:
        raise LimitError(f"{m:,} triangles is over the limit of {limits.max_triangles:,}", "file")
    if n > limits.max_vertices:
        raise LimitError(f"{n:,} vertices is over the limit of {limits.max_vertices:,}", "file")
    offsets = np.cumsum([0, *counts[:-1]])
    positions = np.concatenate([p.positions for p in parts])
    normals = np.concatenate([p.normals for p in parts])
    indices = np.concatenate([p.faces + o for p, o in zip(parts, offsets, strict=True)])
    face_materials = np.concatenate(
        [np.full(len(p.faces), p.material, dtype=np.uint16) for p in parts]
    )
    uv = None
    if any(p.uv is not None for p in parts):
        uv = np.concatenate(
            [p.uv if p.uv is not None else np.zeros((len(p.positions), 2)) for p in parts]
        )
        untextured = {
            materials[p.material].name
            for p in parts
            if p.uv is None and materials[p.material].texture is not None
        }
        if untextured:
            notes.append(f"textured material without texture coordinates: {sorted(untextured)}")
    else:
        for mat in materials:
            if mat.texture is not None:
                notes.append(
                    f"texture of {mat.name!r} ignored: the mesh has no texture coordinates"
                )
                mat.texture = None
    colors = None
    if any(p.colors is not None for p in parts):
        colors = np.concatenate(
            [p.colors if p.colors is not None else np.ones((len(p.positions), 4)) for p in parts]
        )
    if len(materials) > np.iinfo(np.uint16).max:
        raise LimitError(f"{len(materials):,} materials is over the limit of 65,535", "file")
    # materials that no surviving triangle uses are dropped, ids renumbered
    used = np.unique(face_materials)
    if len(used) != len(materials):
        remap = np.zeros(len(materials), dtype=np.uint16)
        remap[used] = np.arange(len(used), dtype=np.uint16)
        face_materials = remap[face_materials]
        materials = [materials[i] for i in used]
    seen: dict[str, int] = {}
    for mat in materials:  # names are labels in the UI: make them unique
        if mat.name in seen:
            seen[mat.name] += 1
            mat.name = f"{mat.name}.{seen[mat.name]}"
        else:
            seen[mat.name] = 0
    mesh = Mesh(
        positions=positions,
        normals=normals,
        uv=uv,
        colors=colors,
        indices=indices,
        face_materials=face_materials,
        materials=materials,
        name=name,
        format=ext,
        warnings=notes,
    )
    if len(parts) == 1 and parts[0].welded is not None:
        # one part: its topology is the whole mesh's (several parts weld across each other)
        mesh.edges = feature_edges(
            mesh.positions, mesh.indices, mesh.face_materials, parts[0].welded
        )
    return mesh
