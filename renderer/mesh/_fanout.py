"""How many triangles a text mesh's polygons become, counted from the raw bytes.

trimesh fans a k-sided face into k − 2 triangles, and allocates the faces of every polygon
(and, for ASCII PLY and OFF, a Python object per line) before anyone can compare the total with
a limit: a PLY of 255-sided faces took 1.4 GB to be refused. These scans read the face lines
with numpy, a few MiB at a time, so the count costs a pass over the bytes and no more.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

_CHUNK = 1024 * 1024  # bytes per pass: the scratch arrays are some 30 times this
_LEAD = 8  # leading blanks skipped before a line's first token
_DIGITS = 10  # a polygon's corner count is never longer; longer runs read as "huge"
_WS = np.zeros(256, dtype=bool)
_WS[[9, 11, 12, 13, 32]] = True  # space-likes; "\n" ends a line


@dataclass
class _Lines:
    """One chunk's lines: the first two non-blank bytes of each, its first integer (-1 when it
    does not start with one; left empty when not asked for) and its number of tokens."""

    first: np.ndarray  # uint8
    second: np.ndarray  # uint8
    value: np.ndarray  # int64
    tokens: np.ndarray  # int64


def _chunks(data: bytes, start: int) -> Iterator[np.ndarray]:
    """``data[start:]`` in pieces that end at a newline (the last one may not)."""
    buf = np.frombuffer(data, dtype=np.uint8)
    pos = start
    while pos < len(buf):
        end = min(pos + _CHUNK, len(buf))
        if end < len(buf):
            nl = data.rfind(b"\n", pos, end)
            end = nl + 1 if nl >= pos else data.find(b"\n", end) + 1 or len(buf)
        yield buf[pos:end]
        pos = end


def _lines(chunk: np.ndarray, values: bool = True) -> _Lines:
    ends = np.flatnonzero(chunk == 10)
    if len(ends) == 0 or ends[-1] != len(chunk) - 1:
        ends = np.append(ends, len(chunk))
    starts = np.concatenate([[0], ends[:-1] + 1])
    padded = np.concatenate([chunk, np.full(_LEAD + _DIGITS + 2, 10, dtype=np.uint8)])
    space = _WS[padded]
    # tokens: a non-space, non-newline byte after a space, a newline or the chunk start
    solid = ~space & (padded != 10)
    token_start = solid & np.concatenate([[True], ~solid[:-1]])
    count = np.cumsum(token_start[: len(chunk)], dtype=np.int64)
    count = np.concatenate([[0], count])
    tokens = count[ends] - count[starts]
    # the first non-blank byte: skip at most a few leading spaces (more reads as blank)
    lead = np.zeros(len(starts), dtype=np.int64)
    for _ in range(_LEAD):
        more = space[starts + lead]
        if not more.any():
            break
        lead += more
    at = starts + lead
    first, second = padded[at], padded[at + 1]
    if not values:
        return _Lines(first, second, np.empty(0, dtype=np.int64), tokens)
    window = padded[at[:, None] + np.arange(_DIGITS + 1)].astype(np.int64) - 48
    is_digit = (window >= 0) & (window <= 9)
    run = np.cumprod(is_digit, axis=1).astype(bool)
    length = run.sum(axis=1)
    power = np.maximum(length[:, None] - 1 - np.arange(_DIGITS + 1), 0)
    value = np.where(run, window * 10**power, 0).sum(axis=1)
    value = np.where(length == 0, -1, np.where(length > _DIGITS, np.iinfo(np.int64).max, value))
    return _Lines(first, second, value, tokens)


def obj_triangles(data: bytes) -> tuple[int, int]:
    """(faces, triangles) of an OBJ's ``f`` lines: a line of k corners is k − 2 triangles."""
    total = faces = 0
    for chunk in _chunks(data, 0):
        lines = _lines(chunk, values=False)
        face = (lines.first == ord("f")) & _WS[lines.second]
        corners = lines.tokens[face] - 1
        faces += len(corners)
        total += int(np.maximum(corners - 2, 0).sum())
    return faces, total


def counted_face_triangles(
    data: bytes,
    start: int,
    skip: int,
    faces: int,
    comments: bool,
    count_first: bool = True,
    other_tokens: int = 0,
) -> int:
    """Triangles of ``faces`` face lines "k i1 … ik" (OFF, ASCII PLY) after ``skip`` other
    lines from byte ``start``. ``comments``: '#' lines and blank lines don't count as lines
    (OFF, as trimesh reads it). Without ``count_first`` (a PLY whose corner list is not its
    first property) k is the line's tokens less 1 and ``other_tokens``, as it is where a line
    does not start with a number: an overestimate only for a malformed file."""
    total = 0
    seen = 0
    for chunk in _chunks(data, start):
        lines = _lines(chunk)
        if comments:
            keep = (lines.first != 10) & (lines.first != ord("#"))
            value, tokens = lines.value[keep], lines.tokens[keep]
        else:
            value, tokens = lines.value, lines.tokens
        lo = max(skip - seen, 0)
        hi = max(min(skip + faces - seen, len(value)), 0)
        seen += len(value)
        if lo < hi:
            k = value[lo:hi] if count_first else np.full(hi - lo, -1)
            k = np.where(k < 0, tokens[lo:hi] - 1 - other_tokens, k)
            total += int(np.maximum(k - 2, 0).clip(max=2**40).sum())
        if seen >= skip + faces:
            break
    return total
