"""GIMP gradients (``.ggr``), read and written.

The file: ``GIMP Gradient``, ``Name: ...``, the segment count N, then N lines
``left middle right r0 g0 b0 a0 r1 g1 b1 a1 type coloring [left_type right_type]``.
Segments tile [0, 1] exactly; colours are GIMP's "perceptual" RGB, i.e. sRGB-encoded, like
ours. ``type``: 0 linear, 1 curved, 2 sine, 3 sphere increasing, 4 sphere decreasing, 5 step
(GIMP 2.10+: the right colour from ``middle`` on). ``coloring``: 0 RGB, 1 HSV ccw, 2 HSV cw.
GIMP reads exactly N segment lines and ignores the rest of the file.

Writing (what each ramp becomes):

- constant: one step segment per hard edge, its middle on the edge, so at the edge itself the
  right (later) colour wins, as in ours; the segments meet halfway along each band.
- linear, sRGB space: a linear segment between neighbouring stops, middle at the centre, plus
  flat segments before the first and after the last stop. Exact in GIMP.
- smooth, sRGB space: the same with sine segments. GIMP's sine ease differs from smoothstep by
  at most 1% of the step; shade-table reads sine segments back as smooth.
- cubic, or a linear/smooth ramp in linear-light or Oklab space: GIMP has no such segments (its
  gradient tool's "blend color space" is not in the file), so the file holds linear segments
  through the sampled ramp, close at a glance.

Every file ends with a ``# shade-table {...}`` line (ignored by GIMP) holding the exact ramp and
its texel width. A reader that finds it, with segments still the ones written for it, returns
that ramp; a gradient edited and saved by GIMP loses the line and is read from its segments
(width 32). Reading segments: step and flat segments -> a constant ramp; linear (any middle)
and flat -> linear; sine with a centred middle -> smooth; anything else (curved, spheres, HSV,
mixtures) -> linear stops every eighth of the segment.
"""

import colorsys
import itertools
import json
import math

import numpy as np

from renderer.errors import RampError
from renderer.formats.base import (
    Format,
    FormatError,
    LimitError,
    as_format_error,
    as_rgba,
    constant_runs,
    decode_text,
    parse_float,
)
from renderer.ramp.model import DEFAULT_WIDTH, MAX_STOPS, RGBA, Ramp, Stop, evaluate

LINEAR, CURVED, SINE, SPHERE_INCREASING, SPHERE_DECREASING, STEP = range(6)
RGB, HSV_CCW, HSV_CW = range(3)
META_PREFIX = "# shade-table "
MAX_SEGMENTS = MAX_STOPS
_SUBDIVISIONS = 8

Segment = tuple  # (left, middle, right, rgba0, rgba1, type, coloring)


def _segments(ramp: Ramp) -> list[Segment]:
    stops = ramp.stops
    if ramp.interpolation == "constant":
        runs = constant_runs(ramp)
        if len(runs) == 1:
            return [(0.0, 0.5, 1.0, runs[0][2], runs[0][2], STEP, RGB)]
        segs = []
        for k in range(1, len(runs)):
            left = 0.0 if k == 1 else (runs[k - 1][0] + runs[k - 1][1]) / 2
            right = 1.0 if k == len(runs) - 1 else (runs[k][0] + runs[k][1]) / 2
            segs.append((left, runs[k][0], right, runs[k - 1][2], runs[k][2], STEP, RGB))
        return segs

    native = ramp.color_space == "srgb" and ramp.interpolation in ("linear", "smooth")
    if native:
        points = [(s.position, s.color) for s in stops]
        kind = LINEAR if ramp.interpolation == "linear" else SINE
    else:
        # GIMP can't draw these: linear segments through the ramp, 64 across plus the stops.
        us = sorted({*np.linspace(0.0, 1.0, 65).tolist(), *(s.position for s in stops)})
        points = [
            (u, as_rgba(col)) for u, col in zip(us, evaluate(ramp, np.array(us)), strict=True)
        ]
        kind = LINEAR
    segs = []
    first, last = points[0], points[-1]
    if first[0] > 0.0:
        segs.append((0.0, first[0] / 2, first[0], first[1], first[1], LINEAR, RGB))
    for (p0, c0), (p1, c1) in itertools.pairwise(points):
        if p1 > p0:
            segs.append((p0, (p0 + p1) / 2, p1, c0, c1, kind, RGB))
    if last[0] < 1.0:
        segs.append((last[0], (last[0] + 1.0) / 2, 1.0, last[1], last[1], LINEAR, RGB))
    if not segs:  # every stop at one end
        segs.append((0.0, 0.5, 1.0, first[1], last[1], STEP, RGB))
    return segs


def _num(value: float) -> str:
    return repr(float(value))


def write_ggr(ramp: Ramp) -> bytes:
    segs = _segments(ramp)
    name = " ".join((ramp.name or "shade-table ramp").split())
    lines = ["GIMP Gradient", f"Name: {name}", str(len(segs))]
    for left, middle, right, c0, c1, kind, coloring in segs:
        numbers = [left, middle, right, *c0, *c1]
        lines.append(" ".join(_num(v) for v in numbers) + f" {kind} {coloring} 0 0")
    meta = {
        "name": ramp.name,
        "interpolation": ramp.interpolation,
        "color_space": ramp.color_space,
        "width": ramp.width,
        "stops": [[s.position, *s.color] for s in ramp.stops],
    }
    lines.append(META_PREFIX + json.dumps(meta, separators=(",", ":")))
    return ("\n".join(lines) + "\n").encode("utf-8")


def read_ggr(data: bytes) -> Ramp:
    text = decode_text(data, "GIMP gradient")
    lines = text.split("\n")
    if not lines[0].strip().startswith("GIMP Gradient"):
        raise FormatError(f"expected 'GIMP Gradient', got {lines[0]!r:.40}", "line 1")
    n = 1
    name = ""
    if n < len(lines) and lines[n].startswith("Name:"):
        name = lines[n][len("Name:") :].strip()[:200]
        n += 1
    if n >= len(lines) or not lines[n].strip():
        raise FormatError("expected the number of segments", f"line {n + 1}")
    try:
        count = int(lines[n].strip())
    except ValueError:
        raise FormatError(
            f"expected the number of segments, got {lines[n].strip()!r:.40}", f"line {n + 1}"
        ) from None
    if count < 1:
        raise FormatError(f"a gradient needs at least one segment, got {count}", f"line {n + 1}")
    if count > MAX_SEGMENTS:
        raise LimitError(f"{count} segments is over the limit of {MAX_SEGMENTS}", f"line {n + 1}")
    segs = []
    for k in range(count):
        n += 1
        if n >= len(lines) or not lines[n].strip() or lines[n].lstrip().startswith("#"):
            raise FormatError(f"expected segment {k + 1} of {count}", f"line {n + 1}")
        segs.append(_parse_segment(lines[n], f"line {n + 1}"))
    _check_tiling(segs, n - count + 2)

    meta = _metadata(lines[n + 1 :], name)
    if meta is not None and _same_segments(_segments(meta), segs):
        return meta
    width = meta.width if meta is not None else DEFAULT_WIDTH
    try:
        return _ramp_from_segments(segs, name, width)
    except RampError as exc:
        raise as_format_error(exc) from None


def _parse_segment(line: str, where: str) -> Segment:
    tokens = line.split()
    if not 13 <= len(tokens) <= 15:
        raise FormatError(
            f"expected 11 numbers and 2 to 4 integers, got {len(tokens)} fields", where
        )
    numbers = [parse_float(t, where) for t in tokens[:11]]
    try:
        ints = [int(t) for t in tokens[11:]]
    except ValueError:
        raise FormatError(
            f"expected integer blending and coloring types, got {' '.join(tokens[11:])!r:.40}",
            where,
        ) from None
    kind, coloring = ints[0], ints[1]
    if not LINEAR <= kind <= STEP:
        raise FormatError(f"unknown blending type {kind} (0..5)", where)
    if not RGB <= coloring <= HSV_CW:
        raise FormatError(f"unknown coloring type {coloring} (0..2)", where)
    left, middle, right = numbers[:3]
    if not 0.0 <= left <= middle <= right <= 1.0:
        raise FormatError("expected 0 <= left <= middle <= right <= 1", where)
    c0 = tuple(_channel(v, where) for v in numbers[3:7])
    c1 = tuple(_channel(v, where) for v in numbers[7:11])
    return (left, middle, right, c0, c1, kind, coloring)


def _channel(value: float, where: str) -> float:
    if not -1e-6 <= value <= 1.0 + 1e-6:
        raise FormatError(f"colour channels must be in [0, 1], got {value!r}", where)
    return min(max(value, 0.0), 1.0)


def _check_tiling(segs: list[Segment], first_line: int) -> None:
    previous = 0.0
    for k, seg in enumerate(segs):
        if abs(seg[0] - previous) > 1e-9:
            raise FormatError(
                "segments must tile 0..1 without gaps or overlaps", f"line {first_line + k}"
            )
        previous = seg[2]
    if abs(previous - 1.0) > 1e-9:
        raise FormatError("the last segment must end at 1", f"line {first_line + len(segs) - 1}")


def _metadata(rest: list[str], name: str) -> Ramp | None:
    for line in rest:
        if not line.startswith(META_PREFIX):
            continue
        try:
            meta = json.loads(line[len(META_PREFIX) :])
            stops = [Stop(float(s[0]), as_rgba(s[1:5])) for s in meta["stops"]]
            return Ramp.create(
                stops,
                meta["interpolation"],
                meta["color_space"],
                meta["width"],
                meta.get("name", name),
            )
        except (ValueError, KeyError, TypeError, IndexError, RecursionError):
            return None  # a damaged trailer is only a comment; the segments still stand
    return None


def _same_segments(a: list[Segment], b: list[Segment]) -> bool:
    if len(a) != len(b):
        return False
    for sa, sb in zip(a, b, strict=True):
        numbers_a = [*sa[:3], *sa[3], *sa[4]]
        numbers_b = [*sb[:3], *sb[3], *sb[4]]
        if sa[5:] != sb[5:] or not all(
            math.isclose(x, y, abs_tol=1e-9) for x, y in zip(numbers_a, numbers_b, strict=True)
        ):
            return False
    return True


def _ramp_from_segments(segs: list[Segment], name: str, width: int) -> Ramp:
    def flat(seg):
        return seg[3] == seg[4]

    def centred(seg):
        return math.isclose(seg[1] - seg[0], seg[2] - seg[1], abs_tol=1e-9)

    kinds = set()
    for seg in segs:
        if flat(seg):
            continue
        if seg[5] == STEP:
            kinds.add("step")
        elif seg[6] == RGB and seg[5] == LINEAR:
            kinds.add("linear")
        elif seg[6] == RGB and seg[5] == SINE and centred(seg):
            kinds.add("sine")
        else:
            kinds.add("other")

    stops: list[tuple[float, tuple]] = []

    def add(position, color):
        if stops and stops[-1][0] == position and stops[-1][1] == color:
            return
        stops.append((position, tuple(color)))

    if kinds <= {"step"}:
        for seg in segs:
            if not stops or stops[-1][1] != seg[3]:
                add(seg[0], seg[3])
            if not flat(seg):
                add(seg[1], seg[4])
        return Ramp.create(stops, "constant", width=width, name=name)

    interpolation = "smooth" if kinds <= {"sine", "step"} else "linear"
    for k, seg in enumerate(segs):
        left, middle, right, c0, c1, kind, coloring = seg
        if not (k == 0 and flat(seg)):
            add(left, c0)
        if flat(seg):
            pass
        elif kind == STEP:
            add(middle, c0)
            add(middle, c1)
        elif coloring == RGB and kind == LINEAR:
            if not centred(seg):
                add(middle, tuple((a + b) / 2 for a, b in zip(c0, c1, strict=True)))
        elif not (interpolation == "smooth" and kind == SINE):
            for j in range(1, _SUBDIVISIONS):
                pos = j / _SUBDIVISIONS
                add(left + (right - left) * pos, _gimp_color(seg, pos))
        if not (k == len(segs) - 1 and flat(seg)):
            add(right, c1)
    if not stops:
        stops.append((0.0, segs[0][3]))
    if len(stops) > MAX_STOPS:
        raise LimitError(
            f"this gradient needs {len(stops)} stops, over the limit of {MAX_STOPS}", "file"
        )
    return Ramp.create(stops, interpolation, width=width, name=name)


def _gimp_color(seg: Segment, pos: float) -> RGBA:
    """GIMP's colour at ``pos`` (0..1 within the segment), after gimp_gradient_get_color_at."""
    left, middle, right, c0, c1, kind, coloring = seg
    span = right - left
    mid = 0.5 if span <= 0 else (middle - left) / span

    def linear(p):
        if p <= mid:
            return 0.0 if mid < 1e-10 else 0.5 * p / mid
        return 1.0 if 1 - mid < 1e-10 else 0.5 + 0.5 * (p - mid) / (1 - mid)

    if kind == CURVED:
        factor = pos ** (math.log(0.5) / math.log(max(mid, 1e-10))) if pos > 0 else 0.0
    elif kind == SINE:
        factor = (math.sin(-math.pi / 2 + math.pi * linear(pos)) + 1) / 2
    elif kind == SPHERE_INCREASING:
        factor = math.sqrt(max(0.0, 1 - (linear(pos) - 1) ** 2))
    elif kind == SPHERE_DECREASING:
        factor = 1 - math.sqrt(max(0.0, 1 - linear(pos) ** 2))
    elif kind == STEP:
        factor = 1.0 if pos >= mid else 0.0
    else:
        factor = linear(pos)

    alpha = c0[3] + (c1[3] - c0[3]) * factor
    rgb: tuple[float, ...]
    if coloring == RGB:
        rgb = tuple(a + (b - a) * factor for a, b in zip(c0[:3], c1[:3], strict=True))
    else:
        h0, s0, v0 = colorsys.rgb_to_hsv(*c0[:3])
        h1, s1, v1 = colorsys.rgb_to_hsv(*c1[:3])
        if coloring == HSV_CCW:
            h = h0 + ((h1 - h0) if h0 < h1 else (1 - (h0 - h1))) * factor
        else:
            h = h0 - ((h0 - h1) if h1 < h0 else (1 - (h1 - h0))) * factor
        rgb = colorsys.hsv_to_rgb(h % 1.0, s0 + (s1 - s0) * factor, v0 + (v1 - v0) * factor)
    return as_rgba(min(max(float(c), 0.0), 1.0) for c in (*rgb, alpha))


FORMATS = {
    "ggr": Format(
        name="ggr",
        extension=".ggr",
        media_type="text/plain",
        description="GIMP gradient (also read by Krita and Inkscape): step segments for "
        "constant ramps, linear or sine segments otherwise",
        write=write_ggr,
        read=read_ggr,
        lossy="GIMP draws smooth as its sine blend (within 1%) and cubic or linear-light/Oklab "
        "ramps as linear segments through the samples; the exact ramp and width ride in "
        "a trailing '# shade-table' line that GIMP drops when it saves",
    ),
}
