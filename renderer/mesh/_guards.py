"""Cheap checks on raw file bytes, run before trimesh allocates anything.

OFF and PLY headers declare element counts that loaders trust: ``OFF\n353535235358 6 0`` would
make numpy reshape into 3.5e11 rows. A declared count that the remaining bytes cannot possibly
hold is refused here, in microseconds.
"""

from __future__ import annotations

import re
import struct

from renderer.errors import LimitError, MeshError

_PLY_SIZES = {
    "char": 1, "int8": 1, "uchar": 1, "uint8": 1,
    "short": 2, "int16": 2, "ushort": 2, "uint16": 2,
    "int": 4, "int32": 4, "uint": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}  # fmt: skip


def check_counts(data: bytes, ext: str, limits) -> None:
    if ext == "off":
        _check_off(data, limits)
    elif ext == "ply":
        _check_ply(data, limits)
    elif ext == "stl":
        _check_stl(data, limits)


def _over(what: str, count: int, limit: int, fmt: str) -> None:
    if count > limit:
        raise LimitError(f"{fmt}: {count:,} {what} is over the limit of {limit:,}", "file")


def _check_off(data: bytes, limits) -> None:
    head = data[:4096].decode("latin-1")
    tokens: list[str] = []
    for line in head.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            tokens.extend(line.split())
        if len(tokens) >= 4:
            break
    if not tokens or not tokens[0].upper().endswith("OFF"):
        raise MeshError("OFF: the file does not start with an 'OFF' header", "file")
    counts = tokens[1:4]
    if len(counts) < 2 or not all(re.fullmatch(r"\d+", c) for c in counts[:2]):
        raise MeshError("OFF: the header has no vertex and face counts", "file")
    nv, nf = int(counts[0]), int(counts[1])
    # the shortest possible rows: "0 0 0\n" per vertex, "3 0 0 0\n" per face
    if nv * 6 + nf * 8 > len(data):
        raise MeshError(
            f"OFF: the header declares {nv:,} vertices and {nf:,} faces, "
            f"more than a {len(data):,}-byte file can hold",
            "file",
        )
    _over("faces", nf, limits.max_triangles, "OFF")
    _over("vertices", nv, limits.max_vertices, "OFF")


def _check_ply(data: bytes, limits) -> None:
    end = data.find(b"end_header", 0, 65536)
    if not data.startswith(b"ply") or end < 0:
        raise MeshError("PLY: no 'ply' ... 'end_header' header", "file")
    body = len(data) - data.find(b"\n", end) - 1
    binary = False
    elements: list[list] = []  # [name, count, min_row_bytes]
    for raw in data[:end].decode("latin-1").splitlines():
        words = raw.split()
        if not words:
            continue
        if words[0] == "format" and len(words) > 1:
            binary = words[1] != "ascii"
        elif words[0] == "element" and len(words) >= 3:
            if not re.fullmatch(r"\d+", words[2]):
                raise MeshError(f"PLY: element {words[1]!r} has a bad count {words[2]!r}", "file")
            elements.append([words[1], int(words[2]), 0])
        elif words[0] == "property" and elements and len(words) >= 3:
            if words[1] == "list" and len(words) >= 5:
                size = _PLY_SIZES.get(words[2], 1)  # an empty list still stores its length
            else:
                size = _PLY_SIZES.get(words[1], 1)
            elements[-1][2] += size if binary else 2  # ascii: a digit and a separator
    need = sum(count * max(row, 1) for _, count, row in elements)
    if need > body:
        desc = ", ".join(f"{count:,} {name}" for name, count, _ in elements)
        raise MeshError(
            f"PLY: the header declares {desc}, more than the {body:,} bytes of data can hold",
            "file",
        )
    for name, count, _ in elements:
        if name == "face":
            _over("faces", count, limits.max_triangles, "PLY")
        elif name == "vertex":
            _over("vertices", count, limits.max_vertices, "PLY")


def _check_stl(data: bytes, limits) -> None:
    if len(data) < 84 or (data[:5].lower() == b"solid" and b"facet" in data[:1024]):
        return  # ascii: bounded by the byte limit
    (count,) = struct.unpack_from("<I", data, 80)
    if 84 + 50 * count == len(data):
        _over("triangles", count, limits.max_triangles, "STL")
    elif 84 + 50 * count > len(data):
        raise MeshError(
            f"STL: the header declares {count:,} triangles, but the file holds "
            f"{max(len(data) - 84, 0) // 50:,} (truncated?)",
            "file",
        )


_GL_COMPONENT = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
_GL_TYPE = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


def gltf_json(data: bytes, ext: str) -> dict | None:
    """The glTF JSON of a .gltf or .glb, or None when it can't be found (trimesh will say)."""
    import json

    try:
        if ext == "glb":
            if data[:4] != b"glTF" or len(data) < 20:
                raise MeshError("GLB: no 'glTF' magic at the start of the file", "file")
            (length,) = struct.unpack_from("<I", data, 12)
            text = data[20 : 20 + length]
        else:
            text = data
        doc = json.loads(text)
    except (ValueError, UnicodeDecodeError) as exc:
        fmt = "GLB" if ext == "glb" else "glTF"
        raise MeshError(f"{fmt}: the JSON is not valid ({exc})", "file") from exc
    return doc if isinstance(doc, dict) else None


def check_gltf(doc: dict, fmt: str) -> None:
    """Buffer views inside their buffers, accessors inside their views, integers everywhere.

    tinygltf's BoundsChecking files (a byteLength of 1e300, counts past the end) otherwise reach
    numpy as floats or huge slices.
    """

    def integer(value, what: str, default=None) -> int:
        if value is None and default is not None:
            return default
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise MeshError(
                f"{fmt}: {what} must be a non-negative integer, got {value!r:.40}", "file"
            )
        return value

    buffers = doc.get("buffers") or []
    views = doc.get("bufferViews") or []
    if not isinstance(buffers, list) or not isinstance(views, list):
        raise MeshError(f"{fmt}: 'buffers' and 'bufferViews' must be lists", "file")
    sizes = [
        integer((b or {}).get("byteLength"), f"buffers[{i}].byteLength")
        for i, b in enumerate(buffers)
    ]
    view_sizes = []
    for i, v in enumerate(views):
        v = v or {}
        b = integer(v.get("buffer"), f"bufferViews[{i}].buffer")
        offset = integer(v.get("byteOffset"), f"bufferViews[{i}].byteOffset", 0)
        length = integer(v.get("byteLength"), f"bufferViews[{i}].byteLength")
        if b >= len(sizes) or offset + length > sizes[b]:
            raise MeshError(f"{fmt}: bufferViews[{i}] reaches past the end of its buffer", "file")
        view_sizes.append(length)
    for i, a in enumerate(doc.get("accessors") or []):
        a = a or {}
        count = integer(a.get("count"), f"accessors[{i}].count")
        if "bufferView" not in a:
            continue  # sparse / zero-filled accessor
        view = integer(a.get("bufferView"), f"accessors[{i}].bufferView")
        offset = integer(a.get("byteOffset"), f"accessors[{i}].byteOffset", 0)
        size = _GL_COMPONENT.get(a.get("componentType"), 1) * _GL_TYPE.get(a.get("type"), 1)
        stride = (views[view] or {}).get("byteStride") if view < len(views) else None
        stride = stride if isinstance(stride, int) and stride > 0 else size
        need = offset + (stride * (count - 1) + size if count else 0)
        if view >= len(view_sizes) or need > view_sizes[view]:
            raise MeshError(
                f"{fmt}: accessors[{i}] ({count:,} elements) reaches past the end of its "
                "buffer view",
                "file",
            )
