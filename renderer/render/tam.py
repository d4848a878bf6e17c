"""Tonal art maps (Praun, Hoppe, Webb and Finkelstein, "Real-Time Hatching", SIGGRAPH 2001):
hatch textures of increasing stroke density, made procedurally from a seed. Pure numpy.

Tone 0 is the lightest. The tones are nested: each is the one before it plus more strokes, so
every stroke of a lighter tone is in every darker one, and blending neighbouring tones (as the
hatching style does) fades strokes in and out instead of swapping one pattern for another.

Each tone keeps the ramp's tone (Praun et al.: strokes are added to a tone until it reaches
its value): the hatching style shows tone t (1-based) of N for ink t / N, so strokes are added
to tone t until its mean ink is t / N (within one stroke segment, ``TonalArtMap.coverage``
records what each reached). The ink is darkness as the ramp measures it (1 − the sRGB grey:
the style lays it on in those terms, styles.glsl ``ink_mix``), so a band's mean darkness is its
texel's. The darkest tone is solid ink: the ramp's black.

Strokes are horizontal in the map (the style turns the map by its angle); from ``cross_from``
on (a 1-based tone number) vertical strokes cross them. A stroke is centred on a texel, which
it inks fully (dark at its centre: a thin stroke is never a grey one), its sides antialiased
by area. ``spacing`` is the distance between the first strokes' centres: a row (or column)
at every ``spacing`` texels, taken in a low-discrepancy order so a light tone's few strokes
are far apart; darker tones then fill the rows in between, farthest from any inked one
first. Each map tiles: strokes wrap at the edges.

``generate(...) -> TonalArtMap``; ``TonalArtMap.tones`` is (N, size, size) float32 ink in
[0, 1], ``coverage`` its mean per tone, ``target`` what each was made to reach.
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
        """(N,) mean ink of each tone, lightest first: measured on the map."""
        return self.tones.mean(axis=(1, 2))

    @property
    def target(self) -> np.ndarray:
        """(N,) the ink each tone was made to reach: t / N for tone t (1-based), the ink at
        which the hatching style shows that tone alone."""
        return target(len(self.tones))

    @property
    def size(self) -> int:
        return self.tones.shape[1]

    def atlas(self) -> np.ndarray:
        """The tones side by side, lightest on the left: (size, N · size) ink."""
        return np.concatenate(list(self.tones), axis=1)


def target(tones: int) -> np.ndarray:
    """(tones,) each tone's mean ink: even steps from bare paper (0) to solid ink (1)."""
    return np.arange(1, tones + 1) / tones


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


def _row_order(rng: np.random.Generator, size: int, spacing: float) -> list[tuple[int, int]]:
    """Every texel row as (class, row), in the order strokes take them: first a row every
    ``spacing`` texels (class 0) in van der Corput order, then the rows between (class 1),
    each the farthest (on the ring) from every row taken before it."""
    rows = max(1, round(size / spacing))
    pitch = size / rows
    first = sorted(range(rows), key=lambda r: _vdc(r) + 0.25 * rng.random())
    order = [int((r + 0.5) * pitch) for r in first]
    taken = np.zeros(size, bool)
    taken[order] = True
    ring = np.arange(size)
    dist = np.full(size, np.inf)
    for j in order:
        d = np.abs(ring - j)
        dist = np.minimum(dist, np.minimum(d, size - d))
    jitter = rng.random(size) * 1e-3  # ties: spread, not top to bottom
    out = [(0, j) for j in order]
    while not taken.all():
        j = int(np.argmax(np.where(taken, -1.0, dist + jitter)))
        taken[j] = True
        d = np.abs(ring - j)
        dist = np.minimum(dist, np.minimum(d, size - d))
        out.append((1, j))
    return out


def _strokes(rng: np.random.Generator, size: int, spacing: float, width: float) -> list:
    """Every stroke of one direction as (class, rows (k,), across ink (k,), along ink (size,)),
    in the order tones take them: each texel row cut into 2-4 segments that meet
    (overlapping by a stroke width), so all of them together ink the row from end to end."""
    out: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
    for klass, j in _row_order(rng, size, spacing):
        across = _overlap(j + 0.5 - width / 2, j + 0.5 + width / 2, size)
        across[j] = 1.0  # the pen's centre: a texel of full ink, however thin the stroke
        rows = np.flatnonzero(across)
        cuts = np.sort(rng.uniform(0, size, rng.integers(2, 5)))
        segments = []
        for k, start in enumerate(cuts):
            end = cuts[k + 1] if k + 1 < len(cuts) else cuts[0] + size
            along = _overlap(start - width / 2, end + width / 2, size).astype(np.float32)
            segments.append((klass, rows, across[rows], along))
        out.extend(segments[i] for i in rng.permutation(len(segments)))
    return out


class _Ink:
    """Two directions of ink and their union 1 − (1 − h)(1 − v) (crossing strokes are
    independent in x and y; strokes of one direction overlap only end to end or side by
    side, where the darker one counts), its sum kept as strokes are stamped."""

    def __init__(self, size: int):
        self.h = np.zeros((size, size))
        self.v = np.zeros((size, size))
        self.total = 0.0
        self.texels = size * size

    def stamp(self, stroke, vertical: bool) -> None:
        _, rows, across, along = stroke
        if vertical:
            old = self.v[:, rows]
            new = np.maximum(old, np.outer(along, across))
            other = self.h[:, rows]
            self.v[:, rows] = new
        else:
            old = self.h[rows]
            new = np.maximum(old, np.outer(across, along))
            other = self.v[rows]
            self.h[rows] = new
        self.total += float(((new - old) * (1.0 - other)).sum())

    def mean(self) -> float:
        return self.total / self.texels

    def tone(self) -> np.ndarray:
        return 1.0 - (1.0 - self.h) * (1.0 - self.v)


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
    # The first crossing tone (1-based); past the last tone when none crosses.
    cross_at = cross_from if cross_from is not None and cross_from <= tones else tones + 1
    queues = {False: _strokes(rng, size, spacing, width), True: _strokes(rng, size, spacing, width)}
    goals = target(tones)

    ink = _Ink(size)
    out = np.empty((tones, size, size), dtype=np.float32)
    turn = False
    for t in range(tones - 1):  # the darkest tone is solid ink
        crossing = t + 1 >= cross_at
        while ink.mean() < goals[t] - 1e-9:
            h, v = queues[False], queues[True] if crossing else []
            if not h and not v:
                break
            # a crossing tone takes the first rows of both directions before any between
            # them, and the two directions in turn
            if h and v and h[0][0] != v[0][0]:
                vertical = v[0][0] < h[0][0]
            else:
                vertical = bool(v) and (turn or not h)
            ink.stamp((v if vertical else h).pop(0), vertical)
            turn = not vertical
        out[t] = ink.tone()
    out[-1] = 1.0
    return TonalArtMap(out)
