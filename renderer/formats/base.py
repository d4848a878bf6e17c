"""What every format module shares: the ``Format`` record, option parsing, text decoding,
number formatting and turning a sampled table back into a ramp.

Readers turn every damaged input into ``FormatError`` (naming the line or field) or, for input
over a limit, ``LimitError``; nothing else may escape them.
"""

import math
import re
import unicodedata
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from renderer.errors import FormatError, LimitError, RampError, whole_number
from renderer.ramp.color import linear_to_srgb, srgb_to_linear
from renderer.ramp.model import (
    ENCODINGS,
    MAPPINGS,
    MAX_STOPS,
    MAX_WIDTH,
    MIN_WIDTH,
    RGBA,
    Ramp,
    Stop,
    sample,
)

MAX_TEXT_BYTES = 4 * 1024 * 1024  # a 4096-texel .shd is about 30 KiB; leave room for comments
MAX_IMAGE_BYTES = 16 * 1024 * 1024
MAX_IMAGE_HEIGHT = 4096

Writer = Callable[..., bytes]
Reader = Callable[[bytes], Ramp]


@dataclass(frozen=True)
class Format:
    """One ramp file format.

    ``write(ramp, **options) -> bytes``; ``read(data) -> Ramp`` or ``None`` for write-only
    formats. ``options`` maps each accepted writer option to a one-line description; ``lossy``
    says what a file in this format does not keep (empty when it keeps the table exactly).
    """

    name: str
    extension: str
    media_type: str
    description: str
    write: Writer
    read: Reader | None = None
    lossy: str = ""
    options: Mapping[str, str] = field(default_factory=dict)
    # The file name's ending when it depends on the options (a bundle's ".godot.zip").
    extension_for: Callable[[Mapping], str] | None = None

    @property
    def readable(self) -> bool:
        return self.read is not None

    def file_extension(self, options: Mapping) -> str:
        return self.extension_for(options) if self.extension_for else self.extension

    def describe(self) -> dict:
        """A JSON-ready summary (for ``GET /api/formats`` and the CLI)."""
        return {
            "name": self.name,
            "extension": self.extension,
            "media_type": self.media_type,
            "description": self.description,
            "readable": self.readable,
            "lossy": self.lossy,
            "options": dict(self.options),
        }


#: characters that change how text reads, not what it says: C0 controls and DEL, and the
#: bidirectional marks, embeddings, overrides and isolates (U+202E shows "gnp.exe" as "exe.png")
CONTROL_CHARACTERS = re.compile("[\x00-\x1f\x7f\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def file_stem(name: str, fallback: str = "ramp") -> str:
    """A file-name-safe stem from a ramp name: 'Lander two-tone' -> 'lander-two-tone'."""
    text = CONTROL_CHARACTERS.sub("", unicodedata.normalize("NFKC", name or "")).strip()
    text = re.sub(r"[\\/:*?\"<>|]+", "", text)
    text = re.sub(r"\s+", "-", text).strip(".-").lower()
    return text[:100] or fallback


# --- writer options ------------------------------------------------------------------------

# ASCII digits only ("²".isdigit() is true, but int() refuses it), and under Python's
# 4300-digit limit for int(str).
_INTEGER = re.compile(r"\s*[+-]?[0-9]{1,4000}\s*")


def int_option(options: Mapping, key: str, default: int, lo: int, hi: int) -> int:
    """An integer option; strings of digits (query parameters) are accepted."""
    value = options.get(key, default)
    if isinstance(value, str) and _INTEGER.fullmatch(value):
        value = int(value)
    return whole_number(value, key, lo, hi, FormatError)


def choice_option(options: Mapping, key: str, default: str, choices: tuple) -> str:
    value = options.get(key, default)
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)
    if value not in choices:
        raise FormatError(f"must be one of {', '.join(map(str, choices))}, got {value!r:.40}", key)
    return value


MAPPING_OPTION = (
    "clamped (u = max(N·L, 0), default) or half_lambert (for consumers that "
    "index with u = 0.5·N·L + 0.5: three.js, Unity Toon): the table resampled so "
    "it shades as the clamped one does"
)
ENCODING_OPTION = "srgb (default) or linear: linear-light colour channels"


def mapping_option(value: object) -> str:
    """The ``mapping`` writer option (docs/DESIGN.md §2), validated; ``FormatError`` otherwise."""
    return choice_option({"mapping": value}, "mapping", "clamped", MAPPINGS)


def texels(ramp: Ramp, mapping: object = "clamped", encoding: object = "srgb") -> np.ndarray:
    """The (W, 4) float32 table a texel writer writes, for the ``mapping`` and ``encoding``
    options (strings from a query string, or already parsed). Every writer that writes texels
    goes through here, so the options mean the same in each."""
    mapping = mapping_option(mapping)
    encoding = choice_option({"encoding": encoding}, "encoding", "srgb", ENCODINGS)
    return sample(ramp, mapping=mapping, encoding=encoding)


def map_position(p: float, mapping: str) -> float:
    """Where a clamped-mapping position ``p`` lands for ``mapping``: half-Lambert shows the
    clamped ramp at max(2u − 1, 0), so p moves to (1 + p) / 2 (all of [0, ½] shows u = 0)."""
    return p if mapping == "clamped" else 0.5 + 0.5 * p


# --- reading text --------------------------------------------------------------------------


def decode_text(data: bytes, what: str) -> str:
    """Bytes -> text with ``\\n`` line ends. Refuses empty, oversized and non-UTF-8 input."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise FormatError(f"expected the bytes of a {what} file", "file")
    data = bytes(data)
    if len(data) > MAX_TEXT_BYTES:
        raise LimitError(
            f"{len(data)} bytes is over the limit of {MAX_TEXT_BYTES} for a {what} file", "file"
        )
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FormatError(f"not UTF-8 text (bad byte at offset {exc.start})", "file") from None
    if not text.strip():
        raise FormatError(f"the {what} file is empty", "file")
    if "\x00" in text:
        raise FormatError(f"a {what} file is text, but this one holds NUL bytes", "file")
    return text.replace("\r\n", "\n").replace("\r", "\n")


def parse_float(token: str, where: str, what: str = "a number") -> float:
    """A finite float, or FormatError naming ``where`` (e.g. ``"line 7"``)."""
    try:
        value = float(token)
    except ValueError:
        raise FormatError(f"expected {what}, got {token!r:.40}", where) from None
    if not math.isfinite(value):
        raise FormatError(
            f"expected {what}, got {token!r:.40} (NaN and infinity are refused)", where
        )
    return value


def check_unit(value: float, where: str, what: str) -> float:
    if not 0.0 <= value <= 1.0:
        raise FormatError(f"{what} must be in [0, 1], got {value!r}", where)
    return value


def constant_runs(ramp: Ramp) -> list[tuple[float, float, tuple]]:
    """A constant ramp as ``(start, end, rgba)`` runs covering [0, 1] left to right: each stop's
    colour from its position to the next stop's (the first from 0). Empty runs (a stop hidden
    by a later one at the same position, or a last stop at exactly 1) are dropped and
    neighbours of equal colour merged."""
    stops = ramp.stops
    runs: list[list] = []
    for k, stop in enumerate(stops):
        start = 0.0 if k == 0 else stop.position
        end = stops[k + 1].position if k + 1 < len(stops) else 1.0
        if end <= start:
            continue
        if runs and runs[-1][2] == stop.color:
            runs[-1][1] = end
        else:
            runs.append([start, end, stop.color])
    if not runs:  # every stop at 1.0: the colour of the last one everywhere
        runs.append([0.0, 1.0, stops[-1].color])
    runs[0][0] = 0.0
    return [(a, b, c) for a, b, c in runs]


def as_format_error(exc: RampError) -> FormatError | LimitError:
    """A RampError raised while building the imported ramp, as the reader's FormatError.

    A LimitError passes through as it is, so an over-limit file still answers 413.
    """
    if isinstance(exc, LimitError):
        return exc
    return FormatError(exc.message, exc.field)


# --- writing numbers -----------------------------------------------------------------------


def shortest_float(value: float) -> str:
    """The shortest decimal that reads back as the same float32, with at least one decimal
    (``1.0``, ``0.9``, ``0.05``), so a table written and read again is bit-for-bit the same."""
    return np.format_float_positional(np.float32(value), unique=True, trim="0")


def shortest_level(value: float) -> str:
    """Like ``shortest_float``, but a value that is exactly an 8-bit level k/255 (a hex colour)
    prints as the shortest decimal d with round(d * 255) == k: 230/255 prints ``0.9``, so an
    8-bit value survives a trip through text and a hex colour at the same precision."""
    v32 = np.float32(value)
    k = round(float(v32) * 255.0)
    if 0 <= k <= 255 and np.float32(k / 255.0) == v32:
        for digits in range(1, 7):
            d = round(k / 255.0, digits)
            if round(d * 255.0) == k:
                return f"{d:.{digits}f}"
    return shortest_float(value)


def grey(table: np.ndarray, channel: str = "luma") -> np.ndarray:
    """(W, 4) sRGB-encoded table -> (W,) grey, sRGB-encoded.

    A grey table (r == g == b) gives its own values exactly. Otherwise ``luma`` is the
    relative luminance (Rec. 709 weights, in linear light, encoded again) and ``red`` the red
    channel.
    """
    rgb = np.asarray(table, dtype=np.float64)[:, :3]
    if channel == "red" or np.all(rgb[:, 0:1] == rgb):
        return rgb[:, 0].copy()
    y = srgb_to_linear(rgb) @ np.array([0.2126, 0.7152, 0.0722])
    return linear_to_srgb(y)


# --- tables back to ramps ------------------------------------------------------------------


def ramp_from_table(
    table: np.ndarray, *, name: str = "", style: str = "auto", quantum: float | None = None
) -> Ramp:
    """A (W, 4) table of sRGB-encoded texels -> the simplest ramp that samples back to it.

    ``style="constant"`` gives a constant ramp with a stop at each run of equal texels (stop at
    i/W, the texel's left edge), which samples back exactly at width W. ``style="auto"`` does
    that when runs average two or more texels, and otherwise gives a linear ramp with stops at
    texel centres, dropping stops that interpolation reproduces. ``quantum`` (e.g. 255) says
    the table is quantised, so "reproduces" means "rounds to the same level"; ``None`` means
    bit-for-bit at float32. Over ``MAX_STOPS`` stops -> LimitError.
    """
    table = np.asarray(table, dtype=np.float64)
    w = len(table)
    if w < MIN_WIDTH:
        raise FormatError(f"a table needs at least {MIN_WIDTH} texels, got {w}", "file")
    if w > MAX_WIDTH:
        raise LimitError(f"{w} texels is over the limit of {MAX_WIDTH}", "file")
    changes = np.flatnonzero(np.any(table[1:] != table[:-1], axis=1)) + 1
    starts = [0, *changes.tolist()]
    if (style == "constant" or 2 * len(starts) <= w) and len(starts) <= MAX_STOPS:
        stops = [Stop(i / w, as_rgba(table[i])) for i in starts]
        return Ramp.create(stops, "constant", width=w, name=name)

    centres = (np.arange(w, dtype=np.float64) + 0.5) / w
    keep = _simplify(table, centres, quantum)
    for indices in (keep, range(w)):
        if len(indices) > MAX_STOPS:
            continue
        ramp = Ramp.create(
            [Stop(float(centres[i]), as_rgba(table[i])) for i in indices],
            "linear",
            width=w,
            name=name,
        )
        if _same(sample(ramp).astype(np.float64), table, quantum):
            return ramp
    raise LimitError(
        f"this table of {w} texels has {len(starts)} runs and needs more than "
        f"{MAX_STOPS} stops to reproduce",
        "file",
    )


def as_rgba(values: Iterable[float]) -> RGBA:
    """Four channels as a fixed-length RGBA tuple; any other count raises ValueError."""
    r, g, b, a = (float(c) for c in values)
    return (r, g, b, a)


def _same(a: np.ndarray, b: np.ndarray, quantum: float | None) -> bool:
    if quantum is None:
        return np.array_equal(a.astype(np.float32), b.astype(np.float32))
    return np.array_equal(np.round(a * quantum), np.round(b * quantum))


def _simplify(table: np.ndarray, centres: np.ndarray, quantum: float | None) -> list[int]:
    """Greedy: from each kept texel, reach as far as a straight line reproduces every texel
    in between. The arithmetic is evaluate()'s, so the check is exact."""
    w = len(table)
    keep = [0]
    a, b = 0, 1
    while b < w - 1:
        c = b + 1
        js = np.arange(a + 1, c)
        t = (centres[js] - centres[a]) / (centres[c] - centres[a])
        line = table[a] + (table[c] - table[a]) * t[:, None]
        if _same(np.clip(line, 0.0, 1.0), table[js], quantum):
            b = c
        else:
            keep.append(b)
            a, b = b, b + 1
    keep.append(w - 1)
    return keep
