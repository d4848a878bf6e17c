"""Ramps as source code: a CSS ``linear-gradient``, and constant texel arrays with a lookup
function for GLSL, HLSL and C (the C header's grey table is the article's float shade table).

Texel values are printed as the shortest decimal that is the same float32, so the arrays hold
exactly the table ``sample`` gives. The lookup takes u (``max(N·L, 0)`` for the default
``clamped`` mapping) and returns texel ``min(floor(u * W), W - 1)``, which is what a GL_NEAREST,
clamp-to-edge 1D texture returns.
"""

import re

import numpy as np

from renderer.formats.base import (
    Format,
    constant_runs,
    grey,
    map_position,
    shortest_float,
    shortest_level,
    texels,
)
from renderer.formats.options import ENCODING, MAPPING, Option, OptionError, specs
from renderer.ramp.color import format_hex
from renderer.ramp.model import Ramp, evaluate

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}")
_CSS_SPACE = {"srgb": "", "linear": " in srgb-linear", "oklab": " in oklab"}
# A selector as the file writes it before its "{": type, class, id, attribute and pseudo-class
# selectors with combinators and lists. Nothing that ends the rule or the stylesheet ("{", "}",
# ";", "<" of "</style>"), starts an at-rule ("@import") or a comment, escapes ("\\") or
# loads anything ("url(").
_SELECTOR_CHARS = re.compile(r"[A-Za-z0-9_\-.#:*>+~,\[\]=\"'()|^$ ]{1,200}")
_SELECTOR_START = re.compile(r"[A-Za-z_*.#\[:]")
_PAIRS = {"]": "[", ")": "("}


def _symbol(symbol: object) -> str:
    if not isinstance(symbol, str) or not _IDENTIFIER.fullmatch(symbol):
        raise OptionError("must be a C identifier of at most 64 characters", "symbol")
    return symbol


def _selector(selector: object) -> str:
    """A CSS selector the rule can safely start with, or ``OptionError`` naming ``selector``."""
    text = str(selector).strip()
    why = ""
    if not _SELECTOR_CHARS.fullmatch(text) or not _SELECTOR_START.match(text):
        why = "letters, digits and . # : * > + ~ , [ ] = ( ) quotes only, starting a selector"
    elif re.search(r"url\s*\(|expression\s*\(", text, re.IGNORECASE):
        why = "no url() or expression()"
    elif not _balanced(text):
        why = "brackets, parentheses and quotes must be closed"
    if why:
        raise OptionError(f"must be a CSS selector ({why}), got {text!r:.40}", "selector")
    return text


def _balanced(text: str) -> bool:
    stack: list[str] = []
    quote = ""
    for c in text:
        if quote:
            quote = "" if c == quote else quote
        elif c in "\"'":
            quote = c
        elif c in "[(":
            stack.append(c)
        elif c in _PAIRS and (not stack or stack.pop() != _PAIRS[c]):
            return False
    return not stack and not quote


def _header(ramp: Ramp, encoding: str, mapping: str, open_: str, close: str, line: str) -> str:
    u = "max(N·L, 0)" if mapping == "clamped" else "0.5·N·L + 0.5"
    name = (ramp.name or "untitled").replace("*/", "* /").replace("\n", " ")
    return "\n".join(
        [
            f'{open_} shade-table: "{name}", {ramp.interpolation} ramp, {ramp.width} texels,',
            f"{line} {encoding}-encoded RGBA. Index with u = {u}: texel i covers [i/W, (i+1)/W).",
            f"{line} Generated file; edit the ramp, not this table. {close}".rstrip(),
            "",
        ]
    )


def _rows(table, open_: str, close: str, suffix: str = "") -> str:
    """The array body all three code writers share: one texel per line, ``open_`` then its
    shortest-float32 channels (each followed by ``suffix``, e.g. C's ``f``) then ``close``."""
    return ",\n".join(
        f"    {open_}" + ", ".join(shortest_float(c) + suffix for c in t) + close for t in table
    )


def _percent(p: float) -> str:
    return f"{round(p * 100, 4):g}%"


def write_css(ramp: Ramp, selector: str = ".shade-table-ramp", mapping: str = "clamped") -> bytes:
    """A rule whose ``--shade-table-ramp`` custom property holds the gradient (left = u 0).

    Constant ramps get hard stops at the stop positions. Linear ramps use their stops, with
    CSS Color 4's ``in srgb-linear`` / ``in oklab`` for those colour spaces. Smooth and cubic
    ramps (no CSS equivalent) are written as their texels, one stop at each texel centre.
    ``mapping=half_lambert`` moves every position p to (1 + p) / 2 and fills [0, ½] with the
    colour at u = 0 (the texel writers' resampling, without a texel grid)."""
    parts = []
    if ramp.interpolation == "constant":
        for k, (start, end, color) in enumerate(constant_runs(ramp)):
            hexa = format_hex(color)
            start = 0.0 if k == 0 else map_position(start, mapping)
            parts += [f"{hexa} {_percent(start)}", f"{hexa} {_percent(map_position(end, mapping))}"]
        space = ""
    elif ramp.interpolation == "linear":
        if mapping != "clamped":
            # [0, ½] shows u = 0: flat to 50%, unless the first stop (now at 50% or past it)
            # has that colour anyway (it differs only under a hard edge at 0).
            first = format_hex(tuple(float(c) for c in evaluate(ramp, np.array([0.0]))[0]))
            parts = [f"{first} 0%"]
            if first != format_hex(ramp.stops[0].color):
                parts.append(f"{first} 50%")
        parts += [
            f"{format_hex(s.color)} {_percent(map_position(s.position, mapping))}"
            for s in ramp.stops
        ]
        space = _CSS_SPACE[ramp.color_space]
    else:
        table = texels(ramp, mapping)
        w = len(table)
        parts = [f"{format_hex(t)} {_percent((i + 0.5) / w)}" for i, t in enumerate(table)]
        space = _CSS_SPACE[ramp.color_space]
    body = ",\n    ".join(parts)
    name = (ramp.name or "untitled").replace("*/", "* /")
    u = "" if mapping == "clamped" else " (half-Lambert: u = 0.5·N·L + 0.5)"
    return (
        f'/* shade-table: "{name}", {ramp.interpolation} ramp; u = 0 at the left{u}. */\n'
        f"{selector} {{\n"
        f"  --shade-table-ramp: linear-gradient(to right{space},\n    {body});\n"
        f"  background-image: var(--shade-table-ramp);\n}}\n"
    ).encode()


def write_glsl(
    ramp: Ramp, symbol: str = "shade_table", encoding: str = "srgb", mapping: str = "clamped"
) -> bytes:
    table = texels(ramp, mapping, encoding)
    big = symbol.upper()
    rows = _rows(table, "vec4(", ")")
    return (
        _header(ramp, encoding, mapping, "//", "", "//")
        + f"const int {big}_WIDTH = {len(table)};\n"
        + f"const vec4 {big}[{big}_WIDTH] = vec4[{big}_WIDTH](\n{rows}\n);\n\n"
        + f"vec4 {symbol}(float u) {{\n"
        + f"    int i = int(clamp(u, 0.0, 1.0) * float({big}_WIDTH));\n"
        + f"    return {big}[min(i, {big}_WIDTH - 1)];\n}}\n"
    ).encode("utf-8")


def write_hlsl(
    ramp: Ramp, symbol: str = "shade_table", encoding: str = "srgb", mapping: str = "clamped"
) -> bytes:
    table = texels(ramp, mapping, encoding)
    big = symbol.upper()
    rows = _rows(table, "float4(", ")")
    return (
        _header(ramp, encoding, mapping, "//", "", "//")
        + f"static const uint {big}_WIDTH = {len(table)};\n"
        + f"static const float4 {big}[{len(table)}] = {{\n{rows}\n}};\n\n"
        + f"float4 {symbol}(float u)\n{{\n"
        + f"    uint i = (uint)(saturate(u) * {big}_WIDTH);\n"
        + f"    return {big}[min(i, {big}_WIDTH - 1)];\n}}\n"
    ).encode("utf-8")


def write_h(
    ramp: Ramp, symbol: str = "shade_table", encoding: str = "srgb", mapping: str = "clamped"
) -> bytes:
    """A C99 header: ``<symbol>[W]``, the grey levels as in Lander's article and .shd files
    (same numbers as the shd writer), ``<symbol>_rgba[W][4]``, and lookups."""
    table = texels(ramp, mapping, encoding)
    big = symbol.upper()
    w = len(table)
    levels = grey(table)
    grey_rows = ",\n".join(
        "    " + ", ".join(shortest_level(g) + "f" for g in levels[i : i + 8])
        for i in range(0, w, 8)
    )
    rgba_rows = _rows(table, "{", "}", suffix="f")
    return (
        _header(ramp, encoding, mapping, "/*", "*/", " *")
        + f"#ifndef {big}_H\n#define {big}_H\n\n"
        + f"#define {big}_WIDTH {w}\n\n"
        + f"static const float {symbol}[{big}_WIDTH] = {{\n{grey_rows}\n}};\n\n"
        + f"static const float {symbol}_rgba[{big}_WIDTH][4] = {{\n{rgba_rows}\n}};\n\n"
        + f"static inline int {symbol}_index(float u)\n{{\n"
        + f"    int i = u > 0.0f ? (int)(u * {big}_WIDTH) : 0;\n"
        + f"    return i < {big}_WIDTH ? i : {big}_WIDTH - 1;\n}}\n\n"
        + f"static inline float {symbol}_grey(float u) "
        + f"{{ return {symbol}[{symbol}_index(u)]; }}\n"
        + f"static inline const float *{symbol}_color(float u) "
        + f"{{ return {symbol}_rgba[{symbol}_index(u)]; }}\n\n"
        + f"#endif /* {big}_H */\n"
    ).encode("utf-8")


_CODE_OPTIONS = specs(
    Option(
        "symbol",
        "string",
        "identifier for the table and lookup function: a C identifier of at most 64 characters",
        default="shade_table",
        check=_symbol,
    ),
    ENCODING,
    MAPPING,
)

FORMATS = {
    "css": Format(
        name="css",
        extension=".css",
        media_type="text/css",
        description="a CSS linear-gradient (hard stops for constant ramps) in a custom property",
        write=write_css,
        lossy="no texel width; smooth and cubic ramps become one stop per texel",
        options=specs(
            Option(
                "selector",
                "string",
                "the rule's CSS selector (type, class, id, attribute and pseudo-class "
                "selectors, combinators and lists)",
                default=".shade-table-ramp",
                check=_selector,
            ),
            MAPPING,
        ),
    ),
    "glsl": Format(
        name="glsl",
        extension=".glsl",
        media_type="text/plain",
        description="GLSL: a const vec4 array of texels and a nearest lookup function",
        write=write_glsl,
        options=_CODE_OPTIONS,
    ),
    "hlsl": Format(
        name="hlsl",
        extension=".hlsl",
        media_type="text/plain",
        description="HLSL: a static const float4 array of texels and a nearest lookup function",
        write=write_hlsl,
        options=_CODE_OPTIONS,
    ),
    "h": Format(
        name="h",
        extension=".h",
        media_type="text/x-c",
        description="C header: the float shade table (grey, as in Lander's article), RGBA "
        "texels and lookup functions",
        write=write_h,
        lossy="the grey table is the luminance of a coloured ramp",
        options=_CODE_OPTIONS,
    ),
}
