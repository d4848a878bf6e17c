"""Cheap checks on raw file bytes, run before trimesh allocates anything.

OFF and PLY headers declare element counts that loaders trust: ``OFF\n353535235358 6 0`` would
make numpy reshape into 3.5e11 rows. A declared count that the remaining bytes cannot possibly
hold is refused here, in microseconds; so is a polygon count that fans out past the triangle
limit (a k-gon is k − 2 triangles), counted from the face lines or a binary PLY's first face.
"""

from __future__ import annotations

import re
import struct
import time

from renderer.errors import LimitError, MeshError
from renderer.mesh._fanout import counted_face_triangles, obj_triangles

_PLY_SIZES = {
    "char": 1, "int8": 1, "uchar": 1, "uint8": 1,
    "short": 2, "int16": 2, "ushort": 2, "uint16": 2,
    "int": 4, "int32": 4, "uint": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}  # fmt: skip
_PLY_CODES = {
    "char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h",
    "ushort": "H", "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I",
}  # fmt: skip


class Deadline:
    """The time budget of one load, checked between its steps (trimesh can't be interrupted,
    so a step that has started finishes; the next one doesn't start)."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        self.end = time.monotonic() + seconds

    def check(self) -> None:
        if time.monotonic() > self.end:
            raise LimitError(f"the upload took longer than {self.seconds:g} s to process", "file")


def check_counts(data: bytes, ext: str, limits) -> None:
    if ext == "off":
        _check_off(data, limits)
    elif ext == "ply":
        _check_ply(data, limits)
    elif ext == "stl":
        _check_stl(data, limits)
    elif ext == "obj":
        _fanned("OBJ", *obj_triangles(data), limits)


def _over(what: str, count: int, limit: int, fmt: str) -> None:
    if count > limit:
        raise LimitError(f"{fmt}: {count:,} {what} is over the limit of {limit:,}", "file")


def _fanned(fmt: str, faces: int, triangles: int, limits) -> None:
    if triangles > limits.max_triangles:
        raise LimitError(
            f"{fmt}: its {faces:,} faces fan out to {triangles:,} triangles (a k-sided face is "
            f"k − 2), over the limit of {limits.max_triangles:,}",
            "file",
        )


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
    # trimesh reads the lines after the "OFF" token, comments and blank lines dropped: the
    # counts, nv vertices, then nf faces "k i1 ... ik"
    start = data.find(b"OFF") + 3
    triangles = counted_face_triangles(data, start, 1 + nv, nf, comments=True)
    _fanned("OFF", nf, triangles, limits)


def _check_ply(data: bytes, limits) -> None:
    end = data.find(b"end_header", 0, 65536)
    if not data.startswith(b"ply") or end < 0:
        raise MeshError("PLY: no 'ply' ... 'end_header' header", "file")
    start = data.find(b"\n", end) + 1
    body = len(data) - start
    fmt = "ascii"
    elements: list[_PlyElement] = []
    for raw in data[:end].decode("latin-1").splitlines():
        words = raw.split()
        if not words:
            continue
        if words[0] == "format" and len(words) > 1:
            fmt = words[1]
        elif words[0] == "element" and len(words) >= 3:
            if not re.fullmatch(r"\d+", words[2]):
                raise MeshError(f"PLY: element {words[1]!r} has a bad count {words[2]!r}", "file")
            elements.append(_PlyElement(words[1], int(words[2])))
        elif words[0] == "property" and elements and len(words) >= 3:
            if words[1] == "list" and len(words) >= 5:
                elements[-1].props.append((words[4], words[2], words[3]))
            else:
                elements[-1].props.append((words[2], None, words[1]))
    binary = fmt != "ascii"
    need = sum(e.count * max(e.min_row(binary), 1) for e in elements)
    if need > body:
        desc = ", ".join(f"{e.count:,} {e.name}" for e in elements)
        raise MeshError(
            f"PLY: the header declares {desc}, more than the {body:,} bytes of data can hold",
            "file",
        )
    for e in elements:
        if e.name == "face":
            _over("faces", e.count, limits.max_triangles, "PLY")
        elif e.name == "vertex":
            _over("vertices", e.count, limits.max_vertices, "PLY")
    if any(e.name == "face" and e.count for e in elements):
        triangles = (
            _ply_binary_triangles(data, start, elements, fmt)
            if binary
            else _ply_ascii_triangles(data, start, elements)
        )
        faces = next(e.count for e in elements if e.name == "face")
        _fanned("PLY", faces, triangles, limits)


class _PlyElement:
    def __init__(self, name: str, count: int):
        self.name = name
        self.count = count
        self.props: list[tuple[str, str | None, str]] = []  # (name, list count type, type)

    def min_row(self, binary: bool) -> int:
        """The fewest bytes a row can take (an empty list still stores its length)."""
        if not binary:
            return 2 * len(self.props)  # a digit and a separator
        return sum(_PLY_SIZES.get(c if c else t, 1) for _, c, t in self.props)

    def corner_list(self) -> int | None:
        """Which property holds the face's corners (trimesh: vertex_indices or vertex_index,
        else the only property)."""
        for i, (name, count_type, _) in enumerate(self.props):
            if count_type and name in ("vertex_indices", "vertex_index"):
                return i
        lists = [i for i, (_, c, _) in enumerate(self.props) if c]
        return lists[0] if len(lists) == 1 else None


def _ply_ascii_triangles(data: bytes, start: int, elements: list[_PlyElement]) -> int:
    """One row a line; trimesh keeps blank lines as rows."""
    skip = 0
    for e in elements:
        if e.name == "face":
            col = e.corner_list()
            if col is None:
                return 0
            # k is the first number when the list comes first; else estimate from the tokens
            others = 0 if col == 0 else len(e.props) - 1
            return counted_face_triangles(
                data,
                start,
                skip,
                e.count,
                comments=False,
                count_first=col == 0,
                other_tokens=others,
            )
        skip += e.count
    return 0


def _ply_binary_triangles(data: bytes, start: int, elements: list[_PlyElement], fmt: str) -> int:
    """trimesh sizes every list of an element by its first row: so do we."""
    order = ">" if fmt == "binary_big_endian" else "<"
    pos = start
    for e in elements:
        sizes = []  # bytes of each property in the first row
        lengths = []
        for _, count_type, item_type in e.props:
            item = _PLY_SIZES.get(item_type, 1)
            if count_type is None:
                sizes.append(item)
                lengths.append(1)
                continue
            code = _PLY_CODES.get(count_type, "B")
            here = pos + sum(sizes)
            if here + struct.calcsize(code) > len(data):
                raise MeshError(f"PLY: the {e.name} data is cut short (truncated?)", "file")
            (k,) = struct.unpack_from(order + code, data, here)
            sizes.append(struct.calcsize(code) + max(int(k), 0) * item)
            lengths.append(int(k))
        row = sum(sizes)
        if pos + row * e.count > len(data):
            raise MeshError(
                f"PLY: {e.count:,} {e.name} rows of {row:,} bytes are more than the data holds",
                "file",
            )
        if e.name == "face":
            col = e.corner_list()
            return 0 if col is None else e.count * max(lengths[col] - 2, 0)
        pos += row * e.count
    return 0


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
