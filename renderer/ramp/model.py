"""The ramp model and its sampling to a shade table. Pure numpy; see docs/DESIGN.md §2.

A ramp is a list of colour stops on u in [0, 1] plus the rules for filling the space between
them. ``sample`` turns it into the (W, 4) float32 table that the GL pipeline uploads as a 1D
texture and every file format writes.
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from renderer.errors import LimitError, RampError, whole_number
from renderer.ramp.color import (
    format_hex,
    linear_to_oklab,
    linear_to_srgb,
    oklab_to_linear,
    parse_hex,
    srgb_to_linear,
)

INTERPOLATIONS = ("constant", "linear", "smooth", "cubic")
COLOR_SPACES = ("srgb", "linear", "oklab")
MAPPINGS = ("clamped", "half_lambert")
ENCODINGS = ("srgb", "linear")

DEFAULT_WIDTH = 32  # Lander: "for most objects, a 32-pixel table looks pretty good"
MIN_WIDTH = 2
MAX_WIDTH = 4096
MAX_STOPS = 256
DOCUMENT_VERSION = 1
_DOCUMENT_KEYS = {"version", "name", "stops", "interpolation", "color_space", "width"}

RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class Stop:
    """A colour at a position. ``color`` is sRGB-encoded RGBA, each channel in [0, 1]."""

    position: float
    color: RGBA

    @classmethod
    def from_dict(cls, data: object, field: str = "stops[0]") -> "Stop":
        if not isinstance(data, Mapping):
            raise RampError("a stop must be an object with 'position' and 'color'", field)
        unknown = set(data) - {"position", "color"}
        if unknown:
            raise RampError(f"unknown key {sorted(unknown)[0]!r}", field)
        if "position" not in data:
            raise RampError("missing", f"{field}.position")
        if "color" not in data:
            raise RampError("missing", f"{field}.color")
        return cls(
            _position(data["position"], f"{field}.position"),
            parse_hex(data["color"], f"{field}.color"),
        )

    def to_dict(self) -> dict:
        return {"position": self.position, "color": format_hex(self.color)}


@dataclass(frozen=True)
class Ramp:
    """A validated ramp. Construct with ``Ramp.create`` (or ``from_dict``) to get the checks."""

    stops: tuple[Stop, ...]
    interpolation: str = "constant"
    color_space: str = "srgb"
    width: int = DEFAULT_WIDTH
    name: str = ""
    extra: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def create(
        cls,
        stops,
        interpolation: str = "constant",
        color_space: str = "srgb",
        width: int = DEFAULT_WIDTH,
        name: str = "",
    ) -> "Ramp":
        """Validate and sort. ``stops``: Stop objects or (position, (r, g, b[, a])) pairs."""
        stops = [s if isinstance(s, Stop) else _stop_from_pair(s) for s in stops]
        if not stops:
            raise RampError("a ramp needs at least one stop", "stops")
        if len(stops) > MAX_STOPS:
            raise LimitError(f"{len(stops)} stops is over the limit of {MAX_STOPS}", "stops")
        for i, s in enumerate(stops):
            _position(s.position, f"stops[{i}].position")
            if len(s.color) != 4 or not all(math.isfinite(c) and 0 <= c <= 1 for c in s.color):
                raise RampError("channels must be finite numbers in [0, 1]", f"stops[{i}].color")
        if interpolation not in INTERPOLATIONS:
            raise RampError(f"must be one of {', '.join(INTERPOLATIONS)}", "interpolation")
        if color_space not in COLOR_SPACES:
            raise RampError(f"must be one of {', '.join(COLOR_SPACES)}", "color_space")
        width = _width(width)
        if not isinstance(name, str) or len(name) > 200:
            raise RampError("must be a string of at most 200 characters", "name")
        if not name.isascii():
            try:
                name.encode("utf-8")
            except UnicodeEncodeError:  # a lone surrogate, e.g. from "\\ud800" in JSON
                raise RampError(
                    "must be Unicode text; this holds an unpaired surrogate", "name"
                ) from None
        # sorted() is stable, so stops sharing a position keep their order: the later one wins.
        stops = tuple(sorted(stops, key=lambda s: s.position))
        return cls(stops, interpolation, color_space, width, name)

    @classmethod
    def from_dict(cls, data: object) -> "Ramp":
        """A ramp document (docs/DESIGN.md §2) -> Ramp, with errors that name the field."""
        if not isinstance(data, Mapping):
            raise RampError("a ramp document must be a JSON object")
        unknown = set(data) - _DOCUMENT_KEYS
        if unknown:
            raise RampError(f"unknown key {sorted(unknown)[0]!r}", sorted(unknown)[0])
        version = data.get("version", DOCUMENT_VERSION)
        if version != DOCUMENT_VERSION:
            raise RampError(
                f"unsupported version {version!r}; this build reads version 1", "version"
            )
        raw_stops = data.get("stops")
        if not isinstance(raw_stops, list):
            raise RampError("must be a list of {position, color} objects", "stops")
        if len(raw_stops) > MAX_STOPS:
            raise LimitError(f"{len(raw_stops)} stops is over the limit of {MAX_STOPS}", "stops")
        stops = [Stop.from_dict(s, f"stops[{i}]") for i, s in enumerate(raw_stops)]
        return cls.create(
            stops,
            interpolation=data.get("interpolation", "constant"),
            color_space=data.get("color_space", "srgb"),
            width=data.get("width", DEFAULT_WIDTH),
            name=data.get("name", ""),
        )

    def to_dict(self) -> dict:
        """The versioned JSON document. Colours are quantised to 8-bit hex here."""
        return {
            "version": DOCUMENT_VERSION,
            "name": self.name,
            "stops": [s.to_dict() for s in self.stops],
            "interpolation": self.interpolation,
            "color_space": self.color_space,
            "width": self.width,
        }

    def with_width(self, width: int) -> "Ramp":
        return replace(self, width=_width(width))

    def sample(
        self, width: int | None = None, mapping: str = "clamped", encoding: str = "srgb"
    ) -> np.ndarray:
        return sample(self, width, mapping, encoding)


def sample(
    ramp: Ramp, width: int | None = None, mapping: str = "clamped", encoding: str = "srgb"
) -> np.ndarray:
    """The shade table: (W, 4) float32 RGBA in [0, 1].

    Texel i holds the ramp at the texel centre u = (i + 0.5) / W, so a GL_NEAREST,
    clamp-to-edge lookup of u in [i/W, (i+1)/W) returns texel i.

    ``mapping="half_lambert"`` gives the table for a consumer that indexes with
    u' = 0.5 N·L + 0.5 (three.js, Unity): texel i then holds the clamped ramp at
    max(2u' - 1, 0), so both consumers shade a surface alike.
    ``encoding="linear"`` decodes the result to linear light (for float textures that the
    shader reads without an sRGB format).
    """
    w = ramp.width if width is None else _width(width)
    if mapping not in MAPPINGS:
        raise RampError(f"must be one of {', '.join(MAPPINGS)}", "mapping")
    if encoding not in ENCODINGS:
        raise RampError(f"must be one of {', '.join(ENCODINGS)}", "encoding")
    u = (np.arange(w, dtype=np.float64) + 0.5) / w
    if mapping == "half_lambert":
        u = np.maximum(2.0 * u - 1.0, 0.0)
    table = evaluate(ramp, u)
    if encoding == "linear":
        table[:, :3] = srgb_to_linear(table[:, :3])
    return table.astype(np.float32)


def evaluate(ramp: Ramp, u: np.ndarray) -> np.ndarray:
    """The ramp at arbitrary u: (n,) float -> (n, 4) float64, sRGB-encoded."""
    u = np.asarray(u, dtype=np.float64)
    positions = np.array([s.position for s in ramp.stops])
    colors = np.array([s.color for s in ramp.stops], dtype=np.float64)
    # Number of stops at or before u; at a shared position this counts them all, so the later
    # stop of a hard edge wins.
    after = np.searchsorted(positions, u, side="right")
    if ramp.interpolation == "constant" or len(positions) == 1:
        return colors[np.clip(after - 1, 0, len(colors) - 1)].copy()

    space = _to_space(colors, ramp.color_space)
    left = np.clip(after - 1, 0, len(positions) - 2)
    right = left + 1
    span = positions[right] - positions[left]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(span > 0, (u - positions[left]) / span, 1.0)
    t = np.clip(t, 0.0, 1.0)[:, None]

    if ramp.interpolation == "cubic":
        p0 = space[np.maximum(left - 1, 0)]
        p1, p2 = space[left], space[right]
        p3 = space[np.minimum(right + 1, len(space) - 1)]
        mixed = 0.5 * (
            2 * p1
            + (p2 - p0) * t
            + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2
            + (3 * p1 - p0 - 3 * p2 + p3) * t**3
        )
    else:
        if ramp.interpolation == "smooth":
            t = t * t * (3.0 - 2.0 * t)
        mixed = space[left] + (space[right] - space[left]) * t

    out = _from_space(mixed, ramp.color_space)
    out = np.clip(out, 0.0, 1.0)
    # Before the first stop and after the last: the end colours, exactly.
    out[after == 0] = colors[0]
    out[after == len(positions)] = colors[-1]
    return out


def _to_space(colors: np.ndarray, space: str) -> np.ndarray:
    out = colors.copy()
    if space == "linear":
        out[:, :3] = srgb_to_linear(colors[:, :3])
    elif space == "oklab":
        out[:, :3] = linear_to_oklab(srgb_to_linear(colors[:, :3]))
    return out


def _from_space(values: np.ndarray, space: str) -> np.ndarray:
    out = values.copy()
    if space == "linear":
        out[:, :3] = linear_to_srgb(values[:, :3])
    elif space == "oklab":
        out[:, :3] = linear_to_srgb(oklab_to_linear(values[:, :3]))
    return out


def _position(value: object, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise RampError(f"must be a number in [0, 1], got {value!r:.40}", field)
    try:
        value = float(value)
    except OverflowError:  # an integer past the float range
        raise RampError(f"must be a number in [0, 1], got {value!r:.40}", field) from None
    if not math.isfinite(value) or not 0.0 <= value <= 1.0:
        raise RampError(f"must be a number in [0, 1], got {value!r}", field)
    return value


def _width(value: object) -> int:
    return whole_number(value, "width", MIN_WIDTH, MAX_WIDTH, RampError, " texels")


def _stop_from_pair(pair) -> Stop:
    try:
        position, color = pair
        color = tuple(float(c) for c in color)
        position = float(position)
    except (TypeError, ValueError):
        raise RampError(
            "a stop must be a Stop or a (position, (r, g, b[, a])) pair", "stops"
        ) from None
    if len(color) == 3:
        color = (*color, 1.0)
    return Stop(position, color)
