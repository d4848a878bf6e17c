"""Why trimesh failed on a text mesh, in words: which face refers to a vertex that isn't there.

trimesh says "index 12 is out of bounds for axis 0 with size 8" (OBJ) or "OFF file has a face
index outside the range of its vertices". Only after such a failure, these scans read the
file again line by line to name the face and the line. They are slow (Python) and run only
on the error path.
"""

from __future__ import annotations

import io


def bad_face_index(data: bytes, ext: str) -> str | None:
    """'face 3 (line 27): vertex index 12 is out of range (the file has 8 vertices)', or
    None when no such face is found."""
    if ext == "obj":
        return _obj(data)
    if ext == "off":
        return _off(data)
    return None


def _obj(data: bytes) -> str | None:
    # trimesh indexes all of the file's vertices, negative indices from the end
    vertices = sum(1 for line in io.BytesIO(data) if line.startswith((b"v ", b"v\t")))
    face = 0
    for number, line in enumerate(io.BytesIO(data), 1):
        if not line.startswith((b"f ", b"f\t")):
            continue
        face += 1
        for token in line.split()[1:]:
            head = token.split(b"/", 1)[0]
            try:
                index = int(head)
            except ValueError:
                return (
                    f"face {face} (line {number}): {head.decode('latin-1')[:20]!r} is not "
                    "a vertex index"
                )
            if not -vertices <= index <= vertices:
                return (
                    f"face {face} (line {number}): vertex index {index} is out of range "
                    f"(the file has {vertices:,} vertices)"
                )
    return None


def _off(data: bytes) -> str | None:
    start = data.find(b"OFF")
    if start < 0:
        return None
    rows = []  # (line number, text) of lines that hold something, as trimesh reads them
    number = data[:start].count(b"\n") + 1
    for raw in io.BytesIO(data[start + 3 :]):
        text = raw.split(b"#", 1)[0].strip()
        if text:
            rows.append((number, text))
        number += 1
    if not rows:
        return None
    try:
        vertices, faces = (int(v) for v in rows[0][1].split()[:2])
    except ValueError:
        return None
    sizes: dict[int, tuple[int, int]] = {}  # corners -> the first (face, line) with as many
    for face, (number, text) in enumerate(rows[1 + vertices : 1 + vertices + faces]):
        words = text.split()
        try:
            k = int(words[0])
            corners = [int(w) for w in words[1 : 1 + k]]
        except (ValueError, IndexError):
            return f"face {face} (line {number}): {text[:40].decode('latin-1')!r} is not a face"
        for index in corners:
            if not 0 <= index < vertices:
                return (
                    f"face {face} (line {number}): vertex index {index} is out of range "
                    f"(the file has {vertices:,} vertices, numbered from 0)"
                )
        sizes.setdefault(k, (face, number))
    big = [k for k in sizes if k > 4]
    if big and len(sizes) > 1:  # trimesh fans such polygons only when all faces match
        face, number = sizes[big[0]]
        return (
            f"face {face} (line {number}) has {big[0]} corners: an OFF file that mixes faces "
            "of more than 4 corners with others can't be read (triangulate them first)"
        )
    return None
