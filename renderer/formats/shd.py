"""Jeff Lander's ``.shd`` shade tables (the "Loony" sample app, Game Developer, 2000).

One line per texel, top line first (u = 0). Each line holds one number, the grey level, or two,
grey and alpha, separated by spaces or tabs. His files have 32 lines and two decimals.

Reading accepts CRLF or CR line ends, a UTF-8 BOM, and blank lines before or after the table
(not inside it). The result is a constant ramp with a stop at each run of equal lines, so its
table at the file's width is the file.

Writing prints the table's grey (see ``base.grey``) and, when any texel is not opaque, its
alpha. Numbers are the shortest decimal that reads back as the same value: an 8-bit level k/255
prints as the shortest d with round(d * 255) == k (230/255 -> ``0.9``), anything else as the
shortest float32 decimal, with at least one decimal place, as Lander wrote ``1.0``.
"""

import numpy as np

from renderer.errors import LimitError
from renderer.formats.base import (
    Format,
    FormatError,
    check_unit,
    decode_text,
    grey,
    parse_float,
    ramp_from_table,
    shortest_level,
    texels,
)
from renderer.formats.options import MAPPING, Option, specs
from renderer.ramp.model import MAX_WIDTH, Ramp


def write_shd(
    ramp: Ramp, channel: str = "luma", alpha: str = "auto", mapping: str = "clamped"
) -> bytes:
    """``channel``: ``luma`` or ``red`` for a coloured ramp (a grey one is written as is);
    ``alpha``: ``auto`` (a second column only when some texel is not opaque), ``always``,
    ``never``; ``mapping``: see ``base.texels``."""
    table = texels(ramp, mapping)
    levels = grey(table, channel)
    alphas = table[:, 3]
    two = alpha == "always" or (alpha == "auto" and bool(np.any(alphas != 1.0)))
    lines = []
    for g, a in zip(levels, alphas, strict=True):
        lines.append(f"{shortest_level(g)}\t{shortest_level(a)}" if two else shortest_level(g))
    return ("\n".join(lines) + "\n").encode("ascii")


def read_shd(data: bytes) -> Ramp:
    text = decode_text(data, "shd")
    lines = text.split("\n")
    numbered = [(n, line.strip()) for n, line in enumerate(lines, start=1)]
    while numbered and not numbered[-1][1]:
        numbered.pop()
    while numbered and not numbered[0][1]:
        numbered.pop(0)
    if len(numbered) > MAX_WIDTH:
        raise LimitError(f"{len(numbered)} lines is over the limit of {MAX_WIDTH} texels", "file")
    rows = []
    for n, line in numbered:
        where = f"line {n}"
        if not line:
            raise FormatError("blank line inside the table", where)
        tokens = line.split()
        if len(tokens) > 2:
            raise FormatError(f"expected one or two numbers, got {line!r:.60}", where)
        values = [parse_float(t, where, "one or two numbers") for t in tokens]
        g = check_unit(values[0], where, "grey")
        a = check_unit(values[1], where, "alpha") if len(values) == 2 else 1.0
        rows.append((g, g, g, a))
    if len(rows) < 2:
        raise FormatError(f"a shade table needs at least 2 lines, got {len(rows)}", "file")
    return ramp_from_table(np.array(rows), style="constant")


FORMATS = {
    "shd": Format(
        name="shd",
        extension=".shd",
        media_type="text/plain",
        description="Jeff Lander's .shd shade table: one grey level per line (and optionally "
        "alpha), one line per texel",
        write=write_shd,
        read=read_shd,
        lossy="grey and alpha only: a coloured ramp is written as its luminance (or red "
        "channel); 8-bit levels are written at 8-bit precision",
        options=specs(
            Option(
                "channel",
                "choice",
                "the grey of a coloured ramp: its luminance or its red channel",
                default="luma",
                choices=("luma", "red"),
            ),
            Option(
                "alpha",
                "choice",
                "the second (alpha) column: only when some texel is not opaque, always or never",
                default="auto",
                choices=("auto", "always", "never"),
            ),
            MAPPING,
        ),
    ),
}
