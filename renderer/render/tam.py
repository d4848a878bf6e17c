"""Tonal art maps (Praun, Hoppe, Webb and Finkelstein, "Real-Time Hatching", SIGGRAPH 2001):
hatch textures of increasing stroke density, made procedurally from a seed. Pure numpy.

Tone 0 is the lightest. The tones are nested: each is the one before it plus more strokes, so
every stroke of a lighter tone is in every darker one, and blending neighbouring tones (as the
hatching style does) fades strokes in and out instead of swapping one pattern for another.
Strokes are horizontal in the map (the style turns the map by its angle); from
``cross_from`` on (a 1-based tone number) vertical strokes cross them. ``spacing`` is the
distance between stroke centres in the darkest tone, where every row (and column) is inked
from end to end; lighter tones hold a share of those strokes, spread by a low-discrepancy
order so a light tone's few strokes are far apart. Each map tiles: strokes wrap at the edges.

``generate(...) -> TonalArtMap``; ``TonalArtMap.tones`` is (N, size, size) float32 ink in
[0, 1] (antialiased by exact area), ``coverage`` its mean per tone.
"""

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

MIN_TONES, MAX_TONES = 2, 9
DEFAULT_SIZE = 256


@dataclass(frozen=True, eq=False)
class TonalArtMap:
    tones: np.ndarray  # (N, size, size) float32, lightest first

    @property
    def coverage(self) -> np.ndarray:
        """(N,) mean ink of each tone, lightest first."""
        return self.tones.mean(axis=(1, 2))

    @property
    def size(self) -> int:
        return self.tones.shape[1]

    def atlas(self) -> np.ndarray:
        """The tones side by side, lightest on the left: (size, N · size) ink."""
        return np.concatenate(list(self.tones), axis=1)


def _overlap(lo: float, hi: float, n: int) -> np.ndarray:
    """(n,) share of each texel [i, i + 1) covered by [lo, hi) on a ring of n texels."""
    cover = np.zeros(n)
    edges = np.arange(n + 1, dtype=np.float64)
    for shift in (-n, 0, n):  # [lo, hi) may wrap round either end
        a, b = lo + shift, hi + shift
        cover += np.clip(np.minimum(edges[1:], b) - np.maximum(edges[:-1], a), 0.0, 1.0)
    return np.minimum(cover, 1.0)


def _vdc(i: int) -> float:
    """The base-2 van der Corput number of i: 0, ½, ¼, ¾, ⅛... (rows taken in this order are
    always spread over the whole map)."""
    out, f = 0.0, 0.5
    while i:
        out += f * (i & 1)
        i >>= 1
        f *= 0.5
    return out


def _strokes(rng: np.random.Generator, size: int, spacing: float, width: float) -> list:
    """Every stroke of one direction as (priority, across ink (size,), along ink (size,)):
    each row cut into 2-4 segments that meet (overlapping by a stroke width), so all of them
    together ink the row from end to end."""
    rows = max(1, round(size / spacing))
    pitch = size / rows
    out = []
    for r in range(rows):
        centre = (r + 0.5) * pitch
        across = _overlap(centre - width / 2, centre + width / 2, size)
        cuts = np.sort(rng.uniform(0, size, rng.integers(2, 5)))
        for k, start in enumerate(cuts):
            end = cuts[k + 1] if k + 1 < len(cuts) else cuts[0] + size
            along = _overlap(start - width / 2, end + width / 2, size)
            out.append((_vdc(r) + 0.25 * rng.random(), across, along))
    out.sort(key=lambda s: s[0])
    return out


def _targets(tones: int, across: float, darkest: float, cross_from: int) -> list[float]:
    """Each tone's ink: even steps to the darkest, except that the tones before crossing
    begins (horizontal strokes only) stay under what horizontal strokes can ink, leaving the
    crossing tones the rest in even steps."""
    out = []
    for k in range(1, tones + 1):
        if k < cross_from:
            out.append(min(darkest * k / tones, across * k / cross_from))
        else:
            start = out[cross_from - 2] if cross_from >= 2 else 0.0
            out.append(start + (darkest - start) * (k - cross_from + 1) / (tones - cross_from + 1))
    return out


@lru_cache(maxsize=8)
def generate(
    tones: int = 6,
    size: int = DEFAULT_SIZE,
    stroke_width: float = 1.5,
    spacing: float = 4.0,
    cross_from: int | None = 4,
    seed: int = 1,
) -> TonalArtMap:
    if not MIN_TONES <= tones <= MAX_TONES:
        raise ValueError(f"tones must be {MIN_TONES}..{MAX_TONES}, got {tones}")
    rng = np.random.default_rng(seed)
    width = min(float(stroke_width), float(spacing))
    rows = _strokes(rng, size, spacing, width)
    # The first crossing tone (1-based); past the last tone when none crosses.
    cross_at = cross_from if cross_from is not None and cross_from <= tones else tones + 1
    cross = cross_at <= tones
    cols = _strokes(rng, size, spacing, width) if cross else []

    # Ink per direction: strokes of one direction overlap only end to end (max is their
    # area); crossing ones are independent in x and y, so their union is exact as
    # 1 - (1 - h)(1 - v).
    def stamp(ink, stroke, vertical):
        _, across, along = stroke
        mark = np.outer(along, across) if vertical else np.outer(across, along)
        np.maximum(ink[int(vertical)], mark, out=ink[int(vertical)])

    def tone(ink):
        return 1.0 - (1.0 - ink[0]) * (1.0 - ink[1])

    full = np.zeros((2, size, size))
    for s in rows:
        stamp(full, s, False)
    across = tone(full).mean()  # all the horizontal strokes
    for s in cols:
        stamp(full, s, True)
    targets = _targets(tones, across, tone(full).mean(), cross_at)

    ink = np.zeros((2, size, size))
    out = np.empty((tones, size, size), dtype=np.float32)
    queues = {False: list(rows), True: list(cols)}
    for t in range(tones):
        crossing = cross and t + 1 >= cross_at
        turn = True  # a crossing tone takes vertical and horizontal strokes in turn
        while tone(ink).mean() < targets[t] - 1e-9:
            vertical = turn and crossing and bool(queues[True])
            if not queues[vertical]:
                vertical = not vertical
                if not queues[vertical] or (vertical and not crossing):
                    break
            stamp(ink, queues[vertical].pop(0), vertical)
            turn = not turn
        if t == tones - 1:  # the darkest tone holds every stroke
            ink = full
        out[t] = tone(ink)
    return TonalArtMap(out)
