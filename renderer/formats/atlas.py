"""The ``atlas`` format: several ramps in one texture, for a character with several materials.

Each ramp gets a band of ``padding + row_height + padding`` rows: its table in the middle
``row_height`` rows and copies of that table in the padding rows above and below, so a bilinear
read anywhere between the band's outer row centres mixes only rows of the same ramp (no bleed
into the neighbours), and a read at the band's centre row equals the nearest read there. All
ramps are resampled to one width (the widest, or ``width``).

The zip holds ``atlas.png`` (8-bit sRGB RGBA), ``atlas.json`` (the index: each ramp's name →
v of its row centre, and the layout) and ``atlas.glsl`` (the v table and a lookup that reads
texel floor(u·W) of a ramp, under GL_NEAREST or GL_LINEAR alike). v is measured from the PNG's
first (top) row, which is how GL sees the rows uploaded in file order (three.js: set
``texture.flipY = false``).
"""

import json
import re
from dataclasses import dataclass

import numpy as np

from renderer.formats.base import (
    MAPPING_OPTION,
    Format,
    FormatError,
    LimitError,
    int_option,
    mapping_option,
    shortest_float,
)
from renderer.formats.bundle import zip_files
from renderer.formats.image import _encode_png8
from renderer.ramp.model import MAX_WIDTH, MIN_WIDTH, Ramp, sample

MAX_RAMPS = 64
MAX_ROW_HEIGHT = 64
MAX_PADDING = 16
MAX_HEIGHT = 4096


@dataclass(frozen=True)
class Atlas:
    texels: np.ndarray  # (H, W, 4) float32, sRGB-encoded
    names: list[str]
    v: list[float]  # row centre of each ramp, from the top row
    rows: list[tuple[int, int]]  # each ramp's table rows, first and last
    row_height: int
    padding: int
    mapping: str


def _names(ramps: list[Ramp]) -> list[str]:
    """The ramps' names, made unique (``toon``, ``toon-2``); unnamed ones ``ramp-<i>``."""
    seen: dict[str, int] = {}
    out = []
    for i, ramp in enumerate(ramps):
        name = ramp.name or f"ramp-{i + 1}"
        if name in seen:
            seen[name] += 1
            name = f"{name}-{seen[name]}"
        seen.setdefault(name, 1)
        out.append(name)
    return out


def build(
    ramps: list[Ramp],
    width: object = None,
    row_height: object = 1,
    padding: object = 1,
    mapping: object = "clamped",
) -> Atlas:
    if not ramps:
        raise FormatError("give at least one ramp", "ramps")
    if len(ramps) > MAX_RAMPS:
        raise LimitError(f"{len(ramps)} ramps is over the limit of {MAX_RAMPS}", "ramps")
    w = (
        int_option({"width": width}, "width", max(r.width for r in ramps), MIN_WIDTH, MAX_WIDTH)
        if width is not None
        else max(r.width for r in ramps)
    )
    row_height = int_option({"row_height": row_height}, "row_height", 1, 1, MAX_ROW_HEIGHT)
    padding = int_option({"padding": padding}, "padding", 1, 0, MAX_PADDING)
    mapping = mapping_option(mapping)
    band = row_height + 2 * padding
    height = band * len(ramps)
    if height > MAX_HEIGHT:
        raise LimitError(
            f"{len(ramps)} ramps of {band} rows is {height} rows, over the limit of {MAX_HEIGHT}",
            "row_height",
        )
    texels = np.empty((height, w, 4), dtype=np.float32)
    v, rows = [], []
    for k, ramp in enumerate(ramps):
        texels[k * band : (k + 1) * band] = sample(ramp, w, mapping)[None]
        first = k * band + padding
        rows.append((first, first + row_height - 1))
        v.append((first + row_height / 2) / height)
    return Atlas(texels, _names(ramps), v, rows, row_height, padding, mapping)


def _identifier(name: str) -> str:
    ident = re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").upper()[:48] or "RAMP"
    return f"R_{ident}" if ident[0].isdigit() else ident


def index(atlas: Atlas) -> dict:
    h, w = atlas.texels.shape[:2]
    return {
        "width": w,
        "height": h,
        "row_height": atlas.row_height,
        "padding": atlas.padding,
        "mapping": atlas.mapping,
        "v_origin": "top row",
        "v": dict(zip(atlas.names, atlas.v, strict=True)),
        "ramps": [
            {"name": n, "index": i, "v": v, "rows": list(r)}
            for i, (n, v, r) in enumerate(zip(atlas.names, atlas.v, atlas.rows, strict=True))
        ],
    }


def glsl(atlas: Atlas) -> str:
    h, w = atlas.texels.shape[:2]
    n = len(atlas.names)
    u = "max(N·L, 0)" if atlas.mapping == "clamped" else "0.5·N·L + 0.5"
    ids, used = [], set()
    for i, name in enumerate(atlas.names):
        ident = _identifier(name)
        while ident in used:
            ident += f"_{i}"
        used.add(ident)
        ids.append(f"const int SHADE_TABLE_ATLAS_{ident} = {i};  // {json.dumps(name)}")
    vs = ", ".join(shortest_float(v) for v in atlas.v)
    return "\n".join(
        [
            f"// shade-table atlas: {n} ramps, {w}×{h} texels, {atlas.row_height} row(s) each with "
            f"{atlas.padding} padding row(s) above and below.",
            f"// u = {u}; v from the top row of atlas.png (upload the rows in file order).",
            *ids,
            f"const float SHADE_TABLE_ATLAS_WIDTH = {w}.0;",
            f"const float SHADE_TABLE_ATLAS_V[{n}] = float[{n}]({vs});",
            "",
            "// Texel floor(u·W) of ramp `ramp`: its centre in u, the row centre in v, so",
            "// GL_LINEAR and GL_NEAREST give the same texel.",
            "vec4 shade_table_atlas(sampler2D atlas, int ramp, float u) {",
            "    float i = min(floor(clamp(u, 0.0, 1.0) * SHADE_TABLE_ATLAS_WIDTH),",
            "                  SHADE_TABLE_ATLAS_WIDTH - 1.0);",
            "    return texture(atlas, vec2((i + 0.5) / SHADE_TABLE_ATLAS_WIDTH, "
            "SHADE_TABLE_ATLAS_V[ramp]));",
            "}",
            "",
        ]
    )


def png(atlas: Atlas) -> bytes:
    rgba = np.round(np.clip(atlas.texels.astype(np.float64), 0, 1) * 255).astype(np.uint8)
    return _encode_png8(rgba, {"Software": "shade-table", "Title": "shade-table atlas"})


def write_atlas(ramps: list[Ramp], **options) -> bytes:
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise FormatError(
            f"an atlas takes no option {unknown[0]!r}; it takes {', '.join(_OPTIONS)}", unknown[0]
        )
    atlas = build(ramps, **options)
    return zip_files(
        {
            "atlas.png": png(atlas),
            "atlas.json": (json.dumps(index(atlas), indent=2) + "\n").encode(),
            "atlas.glsl": glsl(atlas).encode(),
        }
    )


_OPTIONS = {
    "width": "texels across (default: the widest ramp's width)",
    "row_height": f"rows per ramp, 1..{MAX_ROW_HEIGHT} (default 1)",
    "padding": f"copies of each ramp's row above and below it, 0..{MAX_PADDING} (default 1): "
    "bilinear reads between ramps never mix two ramps",
    "mapping": MAPPING_OPTION,
}

FORMATS = {
    "atlas": Format(
        name="atlas",
        extension=".atlas.zip",
        media_type="application/zip",
        description="several ramps in one texture (POST /api/ramps/atlas; here an atlas of "
        "one): atlas.png with a padded band per ramp, atlas.json (name → v of the "
        "row centre) and atlas.glsl (a lookup)",
        write=lambda ramp, **options: write_atlas([ramp], **options),
        lossy="8 bits per channel; all ramps at one width",
        options={k: v for k, v in _OPTIONS.items() if k != "width"},
    ),
}
