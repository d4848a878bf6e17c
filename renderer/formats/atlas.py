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

from renderer.formats.base import Format, LimitError, shortest_float
from renderer.formats.bundle import zip_files
from renderer.formats.cost import BASE_BYTES, Cost
from renderer.formats.image import _encode_png8
from renderer.formats.options import MAPPING, Option, OptionError, resolve, specs
from renderer.ramp.model import Ramp, sample

MAX_RAMPS = 64
MAX_ROW_HEIGHT = 64
MAX_PADDING = 16
MAX_HEIGHT = 4096


@dataclass(frozen=True)
class Atlas:
    levels: np.ndarray  # (H, W, 4) uint8, sRGB-encoded: what atlas.png holds
    names: list[str]
    v: list[float]  # row centre of each ramp, from the top row
    rows: list[tuple[int, int]]  # each ramp's table rows, first and last
    row_height: int
    padding: int
    mapping: str


def _names(ramps: list[Ramp]) -> list[str]:
    """The ramps' names, made unique (``toon``, ``toon-2``; a ``toon-2`` already taken by
    another ramp moves the second ``toon`` on to ``toon-3``); unnamed ones ``ramp-<i>``."""
    wanted = [ramp.name or f"ramp-{i + 1}" for i, ramp in enumerate(ramps)]
    used: set[str] = set()
    out = []
    for i, name in enumerate(wanted):
        unique, k = name, 1
        # a later ramp's own name is kept for it: "a", "a", "a-2" gives a, a-3, a-2
        while unique in used or (unique != name and unique in wanted[i + 1 :]):
            k += 1
            unique = f"{name}-{k}"
        used.add(unique)
        out.append(unique)
    return out


def build(
    ramps: list[Ramp], width: int | None, row_height: int, padding: int, mapping: str
) -> Atlas:
    """The atlas of ``ramps`` for resolved options (``ATLAS_OPTIONS``)."""
    if not ramps:
        raise OptionError("give at least one ramp", "ramps")
    if len(ramps) > MAX_RAMPS:
        raise LimitError(f"{len(ramps)} ramps is over the limit of {MAX_RAMPS}", "ramps")
    w = width if width is not None else max(r.width for r in ramps)
    band = row_height + 2 * padding
    height = band * len(ramps)
    if height > MAX_HEIGHT:
        raise LimitError(
            f"{len(ramps)} ramps of {band} rows is {height} rows, over the limit of {MAX_HEIGHT}",
            "row_height",
        )
    # uint8 from the start: the float32 texels and their float64 copy of a 4096² atlas were
    # 0.8 GB before the PNG's 64 MiB
    levels = np.empty((height, w, 4), dtype=np.uint8)
    v, rows = [], []
    for k, ramp in enumerate(ramps):
        table = np.clip(sample(ramp, w, mapping).astype(np.float64), 0, 1)
        levels[k * band : (k + 1) * band] = np.round(table * 255).astype(np.uint8)[None]
        first = k * band + padding
        rows.append((first, first + row_height - 1))
        v.append((first + row_height / 2) / height)
    return Atlas(levels, _names(ramps), v, rows, row_height, padding, mapping)


def _identifier(name: str) -> str:
    ident = re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").upper()[:48] or "RAMP"
    return f"R_{ident}" if ident[0].isdigit() else ident


def index(atlas: Atlas) -> dict:
    h, w = atlas.levels.shape[:2]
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
    h, w = atlas.levels.shape[:2]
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
    return _encode_png8(atlas.levels, {"Software": "shade-table", "Title": "shade-table atlas"})


def write_atlas(ramps: list[Ramp], **options) -> bytes:
    """The atlas zip of ``ramps``; ``options`` as a client sent them (checked here against
    ``ATLAS_OPTIONS``) or resolved already."""
    return zip_atlas(build(ramps, **resolve("atlas", ATLAS_OPTIONS, options)))


def zip_atlas(atlas: Atlas) -> bytes:
    return zip_files(
        {
            "atlas.png": png(atlas),
            "atlas.json": (json.dumps(index(atlas), indent=2) + "\n").encode(),
            "atlas.glsl": glsl(atlas).encode(),
        }
    )


def atlas_cost(values: dict, width: int, ramps: int = 1) -> Cost:
    """The RGBA8 atlas, Pillow's copy and a worst-case PNG; one ramp's float64 table at a
    time; the PNG's zlib, about 6 operations a byte."""
    w = values.get("width") or width
    texels = w * ramps * (values["row_height"] + 2 * values["padding"])
    return Cost(BASE_BYTES + 3 * 4 * texels + 64 * w, 24 * texels, "row_height")


#: the atlas options beside ``width`` (which here means the atlas's, default the widest ramp's)
ATLAS_OPTIONS = specs(
    Option(
        "row_height",
        "int",
        "rows per ramp",
        default=1,
        lo=1,
        hi=MAX_ROW_HEIGHT,
        cost="bytes and work grow with width × ramps × (row_height + 2 padding)",
    ),
    Option(
        "padding",
        "int",
        "copies of each ramp's row above and below it, so bilinear reads between ramps never "
        "mix two ramps",
        default=1,
        lo=0,
        hi=MAX_PADDING,
        cost="bytes and work grow with width × ramps × (row_height + 2 padding)",
    ),
    MAPPING,
)
FORMATS = {
    "atlas": Format(
        name="atlas",
        extension=".atlas.zip",
        media_type="application/zip",
        description="several ramps in one texture (POST /api/ramps/atlas; here an atlas of "
        "one): atlas.png with a padded band per ramp, atlas.json (name → v of the "
        "row centre) and atlas.glsl (a lookup)",
        write=lambda ramp, **values: zip_atlas(build([ramp], None, **values)),
        lossy="8 bits per channel; all ramps at one width",
        options=ATLAS_OPTIONS,
        cost=atlas_cost,
    ),
}
