"""Godot 4 text resources (``.tres``): a ``GradientTexture1D`` with an embedded ``Gradient``.

Field mapping (Godot 4.2+ ``Gradient``):

- ``interpolation_mode``: 0 linear, 1 constant, 2 cubic. Godot's constant mode returns the
  colour of the point at or before the offset, as ours does; its cubic is the same uniform
  Catmull-Rom with the end points repeated. Godot has no smoothstep mode.
- ``interpolation_color_space``: 0 sRGB, 1 linear sRGB, 2 Oklab (sRGB -> linear -> Oklab,
  as ours). Colours in ``PackedColorArray`` are sRGB-encoded RGBA floats.
- ``GradientTexture1D.width`` is the texel width.

Offsets. Godot fills texel i of a ``GradientTexture1D`` with the gradient at i / (W - 1); we
sample texel centres (i + 0.5) / W. The writer maps every position p to the offset
(p·W − 0.5) / (W − 1), which turns one grid into the other, so the texture Godot builds at
``width`` holds our table: linear and cubic segments keep their shape under that affine map
(offsets may lie up to half a texel outside [0, 1]), and constant edges are snapped to halfway
between Godot's samples, so float32 rounding can't move them. A smooth ramp is written as linear
points at Godot's sample offsets (only where a straight line doesn't already give the 8-bit
texels), which Godot reproduces at this width. The reader applies the inverse map (clamped to
[0, 1]) to a ``GradientTexture1D``; a bare ``Gradient`` resource (no texel grid) is read with
offsets as positions and width 32.

The writer also stores the exact ramp in ``metadata/shade_table`` (Godot keeps metadata when it
saves). The reader uses it only while the gradient is still what the writer made of it; once
edited in Godot, the gradient itself is read.
"""

import hashlib
import json
import re

import numpy as np

from renderer.errors import RampError
from renderer.formats.base import (
    Format,
    FormatError,
    LimitError,
    _simplify,
    as_format_error,
    as_rgba,
    decode_text,
    parse_float,
)
from renderer.ramp.model import DEFAULT_WIDTH, MAX_STOPS, MAX_WIDTH, MIN_WIDTH, Ramp, Stop, sample

MODES = {"linear": 0, "constant": 1, "cubic": 2}
SPACES = {"srgb": 0, "linear": 1, "oklab": 2}
_MODE_NAMES = {v: k for k, v in MODES.items()}
_SPACE_NAMES = {v: k for k, v in SPACES.items()}
GODOT_TEXTURE_DEFAULT_WIDTH = 256
_MAX_POINTS = MAX_WIDTH

_SECTION = re.compile(r"\[(\w+)((?:\s+[\w/]+=(?:\"(?:[^\"\\]|\\.)*\"|[^\s\]]+))*)\s*\]$")
_ATTR = re.compile(r"([\w/]+)=(\"(?:[^\"\\]|\\.)*\"|[^\s\]]+)")
_PROPERTY = re.compile(r"([A-Za-z_][\w/.:-]*)\s*=\s*(.*)$")


# --- writing -------------------------------------------------------------------------------


def _gradient_points(ramp: Ramp) -> tuple[int, int, list[float], list[tuple]]:
    """(mode, color space, offsets, colours) in Godot's sample space for ``ramp.width``."""
    w = ramp.width

    def offset(p: float) -> float:
        return (p * w - 0.5) / (w - 1)

    if ramp.interpolation == "constant":
        # Texel i shows stop s when s.position <= (i + 0.5) / W; i0 is the first such texel.
        centres = (np.arange(w, dtype=np.float64) + 0.5) / w
        edges: dict[int, tuple] = {}
        for k, s in enumerate(ramp.stops):
            i0 = 0 if k == 0 else int(np.searchsorted(centres, s.position, side="left"))
            if i0 < w:
                edges[i0] = s.color  # a later stop on the same texel hides the earlier one
        items = sorted(edges.items())
        offsets = [0.0 if i0 == 0 else (i0 - 0.5) / (w - 1) for i0, _ in items]
        return MODES["constant"], SPACES["srgb"], offsets, [c for _, c in items]
    if ramp.interpolation == "smooth":
        table = sample(ramp).astype(np.float64)
        centres = (np.arange(w, dtype=np.float64) + 0.5) / w
        keep = _simplify(table, centres, 255.0)
        return (
            MODES["linear"],
            SPACES["srgb"],
            [i / (w - 1) for i in keep],
            [tuple(float(c) for c in table[i]) for i in keep],
        )
    return (
        MODES[ramp.interpolation],
        SPACES[ramp.color_space],
        [offset(s.position) for s in ramp.stops],
        [s.color for s in ramp.stops],
    )


def _float(value: float) -> str:
    """Godot's own style: float32 precision, no trailing '.0'."""
    return np.format_float_positional(np.float32(value), unique=True, trim="-")


def _string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def write_tres(ramp: Ramp) -> bytes:
    mode, space, offsets, colors = _gradient_points(ramp)
    meta = json.dumps(
        {
            "interpolation": ramp.interpolation,
            "color_space": ramp.color_space,
            "width": ramp.width,
            "stops": [[s.position, *s.color] for s in ramp.stops],
        },
        separators=(",", ":"),
    )
    digest = hashlib.sha1(meta.encode()).digest()
    alphabet = "abcdefghijklmnopqrstuvwxyz0123456789"
    sub_id = "Gradient_" + "".join(alphabet[b % 36] for b in digest[:5])
    lines = [
        '[gd_resource type="GradientTexture1D" load_steps=2 format=3]',
        "",
        f'[sub_resource type="Gradient" id="{sub_id}"]',
        f"interpolation_mode = {mode}",
        f"interpolation_color_space = {space}",
        "offsets = PackedFloat32Array(" + ", ".join(_float(o) for o in offsets) + ")",
        "colors = PackedColorArray(" + ", ".join(_float(c) for col in colors for c in col) + ")",
        "",
        "[resource]",
    ]
    if ramp.name:
        lines.append(f"resource_name = {_string(ramp.name)}")
    lines += [
        f'gradient = SubResource("{sub_id}")',
        f"width = {ramp.width}",
        f"metadata/shade_table = {_string(meta)}",
    ]
    return ("\n".join(lines) + "\n").encode("utf-8")


# --- reading -------------------------------------------------------------------------------


def read_tres(data: bytes) -> Ramp:
    sections = _parse(decode_text(data, "Godot resource"))
    head_tag, head, _, _ = sections[0]
    if head_tag != "gd_resource":
        raise FormatError("not a Godot text resource: expected [gd_resource ...] first", "line 1")
    res_type = _unquote(head.get("type", '""'), "line 1")
    resource = next((s for s in sections if s[0] == "resource"), None)
    if resource is None:
        raise FormatError("no [resource] section", "file")
    props, lines = resource[2], resource[3]

    if res_type == "Gradient":
        gradient, glines, textured = props, lines, False
    else:
        textured = res_type in ("GradientTexture1D", "GradientTexture")
        ref = props.get("gradient")
        if ref is None:
            raise FormatError(f"a {res_type} without a gradient", "gradient")
        m = re.fullmatch(r'SubResource\(\s*"?([^")\s]+)"?\s*\)', ref.strip())
        if not m:
            raise FormatError(
                f'expected SubResource("..."), got {ref!r:.60}', f"line {lines['gradient']}"
            )
        target = next(
            (
                s
                for s in sections
                if s[0] == "sub_resource" and _unquote(s[1].get("id", '""'), "id") == m.group(1)
            ),
            None,
        )
        if target is None:
            raise FormatError(
                f"no sub_resource with id {m.group(1)!r}", f"line {lines['gradient']}"
            )
        gradient, glines = target[2], target[3]

    width = DEFAULT_WIDTH
    if textured:
        width = GODOT_TEXTURE_DEFAULT_WIDTH
        if "width" in props:
            width = _int(props["width"], f"line {lines['width']}")
        if width > MAX_WIDTH:
            raise LimitError(f"width {width} is over the limit of {MAX_WIDTH}", "width")
        if width < MIN_WIDTH:
            raise FormatError(f"width must be at least {MIN_WIDTH}, got {width}", "width")
    name = (
        _unquote(props["resource_name"], "resource_name")[:200] if "resource_name" in props else ""
    )

    mode = _int(gradient.get("interpolation_mode", "0"), "interpolation_mode")
    space = _int(gradient.get("interpolation_color_space", "0"), "interpolation_color_space")
    if mode not in _MODE_NAMES:
        raise FormatError(
            f"unknown interpolation_mode {mode} (0 linear, 1 constant, 2 cubic)",
            "interpolation_mode",
        )
    if space not in _SPACE_NAMES:
        raise FormatError(
            f"unknown interpolation_color_space {space} (0 sRGB, 1 linear, 2 Oklab)",
            "interpolation_color_space",
        )
    offsets = _packed(
        gradient.get("offsets", "PackedFloat32Array(0, 1)"),
        ("PackedFloat32Array", "PoolRealArray", "PackedFloat64Array"),
        f"line {glines.get('offsets', 0)}",
    )
    channels = _packed(
        gradient.get("colors", "PackedColorArray(0, 0, 0, 1, 1, 1, 1, 1)"),
        ("PackedColorArray", "PoolColorArray"),
        f"line {glines.get('colors', 0)}",
    )
    if not offsets:
        raise FormatError("a gradient needs at least one point", "offsets")
    if len(channels) != 4 * len(offsets):
        raise FormatError(f"{len(offsets)} offsets but {len(channels) / 4:g} colours", "colors")
    # Godot clamps colours when it fills an 8-bit texture; so do we.
    colors = [
        as_rgba(min(max(c, 0.0), 1.0) for c in channels[i : i + 4])
        for i in range(0, len(channels), 4)
    ]

    meta = _metadata(props.get("metadata/shade_table"), name)
    if (
        meta is not None
        and textured
        and meta.width == width
        and _same_points(_gradient_points(meta), mode, space, offsets, colors)
    ):
        return meta
    if len(offsets) > MAX_STOPS:
        raise LimitError(f"{len(offsets)} points is over the limit of {MAX_STOPS} stops", "offsets")

    def position(o: float) -> float:
        p = (o * (width - 1) + 0.5) / width if textured else o
        return min(max(p, 0.0), 1.0)

    stops = [Stop(position(o), c) for o, c in zip(offsets, colors, strict=True)]
    try:
        return Ramp.create(stops, _MODE_NAMES[mode], _SPACE_NAMES[space], width, name)
    except RampError as exc:
        raise as_format_error(exc) from None


def _parse(text: str) -> list[tuple[str, dict, dict, dict]]:
    """Sections as (tag, header attributes, properties, property -> line number)."""
    sections: list[tuple[str, dict, dict, dict]] = []
    lines = text.split("\n")
    n = 0
    while n < len(lines):
        line = lines[n].strip()
        n += 1
        if not line or line.startswith(";"):
            continue
        if line.startswith("["):
            m = _SECTION.match(line)
            if not m:
                raise FormatError(f"malformed section header {line!r:.60}", f"line {n}")
            sections.append((m.group(1), dict(_ATTR.findall(m.group(2))), {}, {}))
            continue
        m = _PROPERTY.match(line)
        if not m or not sections:
            raise FormatError(f"expected 'key = value', got {line!r:.60}", f"line {n}")
        key, value, start = m.group(1), m.group(2), n
        while not _balanced(value):  # a value may run over several lines
            if n >= len(lines):
                raise FormatError(
                    f"unterminated value for {key!r} (the file ends)", f"line {start}"
                )
            value += "\n" + lines[n]
            n += 1
        sections[-1][2][key] = value.strip()
        sections[-1][3][key] = start
    if not sections:
        raise FormatError("not a Godot text resource", "file")
    return sections


def _balanced(value: str) -> bool:
    depth, quoted, escaped = 0, False, False
    for ch in value:
        if quoted:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                quoted = False
        elif ch == '"':
            quoted = True
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
    return not quoted and depth <= 0


def _unquote(value: str, where: str) -> str:
    value = value.strip()
    if len(value) < 2 or value[0] != '"' or value[-1] != '"':
        raise FormatError(f"expected a quoted string, got {value!r:.60}", where)
    out, chars = [], iter(value[1:-1])
    escapes = {"n": "\n", "t": "\t", '"': '"', "\\": "\\", "r": "\r"}
    for ch in chars:
        if ch == "\\":
            nxt = next(chars, "")
            out.append(escapes.get(nxt, nxt))
        else:
            out.append(ch)
    return "".join(out)


def _int(value: str, where: str) -> int:
    try:
        return int(value.strip())
    except ValueError:
        raise FormatError(f"expected an integer, got {value.strip()!r:.40}", where) from None


def _packed(value: str, kinds: tuple[str, ...], where: str) -> list[float]:
    m = re.fullmatch(r"(\w+)\((.*)\)", value.strip(), re.S)
    if not m or m.group(1) not in kinds:
        raise FormatError(f"expected {kinds[0]}(...), got {value.strip()!r:.60}", where)
    body = m.group(2).strip()
    if not body:
        return []
    tokens = body.split(",")
    if len(tokens) > 4 * _MAX_POINTS:
        raise LimitError(f"{len(tokens)} values is over the limit", where)
    return [parse_float(t.strip(), where) for t in tokens]


def _metadata(value: str | None, name: str) -> Ramp | None:
    if value is None:
        return None
    try:
        meta = json.loads(_unquote(value, "metadata/shade_table"))
        stops = [Stop(float(s[0]), as_rgba(s[1:5])) for s in meta["stops"]]
        return Ramp.create(stops, meta["interpolation"], meta["color_space"], meta["width"], name)
    except (ValueError, KeyError, TypeError, IndexError, RecursionError):
        return None  # damaged metadata is ignored: the gradient itself still stands


def _same_points(expected, mode, space, offsets, colors) -> bool:
    e_mode, e_space, e_offsets, e_colors = expected
    if (e_mode, e_space, len(e_offsets)) != (mode, space, len(offsets)):
        return False
    a = np.array([*e_offsets, *(c for col in e_colors for c in col)], dtype=np.float64)
    b = np.array([*offsets, *(c for col in colors for c in col)], dtype=np.float64)
    return bool(np.allclose(a, b, rtol=0, atol=1e-6))


FORMATS = {
    "tres": Format(
        name="tres",
        extension=".tres",
        media_type="text/plain",
        description="Godot 4 GradientTexture1D resource with an embedded Gradient "
        "(interpolation_mode 0 linear / 1 constant / 2 cubic; color space 0 sRGB / "
        "1 linear / 2 Oklab); offsets mapped so Godot's texture matches texel for "
        "texel",
        write=write_tres,
        read=read_tres,
        lossy="Godot has no smooth mode: a smooth ramp becomes linear points at Godot's "
        "samples; float32 offsets and colours. The exact ramp rides in "
        "metadata/shade_table",
    ),
}
