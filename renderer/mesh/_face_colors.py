"""Per-face colours onto triangles and corners.

A face's colour must land on that face's own corners: a vertex shared by faces of different
colours is split, one copy per colour, so the cel shader draws every face in its flat colour.

trimesh drops or misplaces some face colours: its OFF reader reads none, and its PLY reader keeps
one colour per *polygon* while it splits quads and larger polygons into several triangles. Both
are mended here by running trimesh's own ``triangulate_quads`` over each face's index, which
gives the source face of every triangle in trimesh's triangle order.
"""

from __future__ import annotations

import re

import numpy as np

_INTEGER = re.compile(r"[+-]?\d+")


def source_faces(lengths: np.ndarray) -> np.ndarray:
    """(m,) the polygon each triangle comes from, for polygons of ``lengths`` corners."""
    from trimesh.geometry import triangulate_quads

    triangles = triangulate_quads([[i] * int(n) for i, n in enumerate(lengths)])
    return np.asarray(triangles, dtype=np.int64).reshape(-1, 3)[:, 0]


def per_triangle(colors: np.ndarray, lengths: np.ndarray | None, triangles: int):
    """Polygon colours (k, 4) onto ``triangles`` triangles, or None if they don't line up."""
    if len(colors) == triangles:
        return colors
    if lengths is None or len(lengths) != len(colors):
        return None
    source = source_faces(lengths)
    return colors[source] if len(source) == triangles else None


def ply_face_lengths(geom) -> np.ndarray | None:
    """Corners per polygon of a PLY trimesh read (from the raw elements it keeps), or None."""
    raw = (getattr(geom, "metadata", None) or {}).get("_ply_raw") or {}
    data = (raw.get("face") or {}).get("data")
    names = (data.dtype.names or ()) if isinstance(data, np.ndarray) else tuple(data or ())
    name = next((n for n in names if n.startswith("vertex_ind")), None)
    if name is None:
        return None
    assert data is not None  # a name was found among its fields
    indices = data[name]
    if isinstance(data, np.ndarray):  # binary: (count, indices) records of one length
        indices = indices["f1"]
    if indices.dtype == object:  # ragged ASCII: one array per polygon
        return np.array([len(i) for i in indices], dtype=np.int64)
    return np.full(len(indices), indices.shape[1], dtype=np.int64)


def off_face_colors(data: bytes, triangles: int) -> tuple[np.ndarray, np.ndarray] | None:
    """(colours (k, 4) uint8, corners per polygon (k,)) of an OFF file trimesh read into
    ``triangles`` triangles, or None when no face has a colour. A face's colour follows its
    indices: three or four integers (0-255) or floats (0-1); a lone integer is a colormap index,
    which needs a colormap the file doesn't carry. Faces without a colour are white (no tint).
    Lines are split as trimesh's reader splits them.
    """
    from trimesh.util import comment_strip, decode_text

    text = comment_strip(decode_text(data)).strip()
    parts = re.split("(COFF|OFF)", text, maxsplit=1)
    if len(parts) != 3:
        return None
    lines = [line for line in str.splitlines(parts[2]) if line and not line.isspace()]
    try:
        n_vertices, n_faces = (int(v) for v in lines[0].split()[:2])
    except (ValueError, IndexError):
        return None
    face_lines = lines[n_vertices + 1 : n_vertices + n_faces + 1]
    # Without colours, a polygon of n corners is n + 1 numbers and n - 2 triangles: one split
    # of the whole block says so, where splitting every line would cost a third of the load.
    if len(" ".join(face_lines).split()) == len(face_lines) * 3 + triangles:
        return None
    rows = [line.split() for line in face_lines]
    try:
        lengths = np.array([int(row[0]) for row in rows], dtype=np.int64)
    except ValueError:
        return None
    colors = np.full((len(rows), 4), 255, dtype=np.uint8)
    found = False
    for i, (row, count) in enumerate(zip(rows, lengths, strict=True)):
        tail = row[count + 1 :]
        if len(tail) not in (3, 4):
            continue
        try:
            if all(_INTEGER.fullmatch(t) for t in tail):
                rgba = np.array([int(t) for t in tail], dtype=np.float64)
            else:
                rgba = np.array([float(t) for t in tail], dtype=np.float64) * 255.0
        except ValueError:
            continue
        if np.isfinite(rgba).all():
            colors[i, : len(tail)] = np.clip(np.round(rgba), 0, 255)
            found = True
    return (colors, lengths) if found else None


def split_corners(faces: np.ndarray, colors: np.ndarray):
    """Each face's colour on its own corners. faces (m, 3), colors (m, 4) uint8.

    Returns (source vertex per new vertex (k,), new faces (m, 3), colour per new vertex (k, 4)):
    one new vertex per (vertex, colour of a face using it), in vertex order.
    """
    c = np.asarray(colors, dtype=np.uint8).astype(np.int64)
    colour = ((c[:, 0] * 256 + c[:, 1]) * 256 + c[:, 2]) * 256 + c[:, 3]
    corner = faces.reshape(-1) * (1 << 32) + np.repeat(colour, 3)
    _, first, inverse = np.unique(corner, return_index=True, return_inverse=True)
    return faces.reshape(-1)[first], inverse.reshape(-1, 3), colors[first // 3]
