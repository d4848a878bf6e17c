"""``tam``: the hatching style's tonal art map (renderer/render/tam.py) for an engine, as a zip of
``<name>.tam.png`` (the tones side by side, lightest on the left, each ``size`` px square,
grey = 1 − ink, 8-bit, linear data), ``<name>.tam.json`` (the tones in order with each one's
mean ink, the layout, and the ramp's texels as ink amounts and tone positions) and
``<name>.tam.glsl`` (the lookup the hatching style does: ink × tones picks the two nearest
tones and blends them; 0 is bare paper). Tone t of N is made to a mean ink of t / N (its
``target`` in the JSON, its measured ``coverage`` beside it): ink is darkness, 1 − the sRGB
grey, so mixing paper and ink as sRGB values by the lookup's cover keeps the ramp's tone.

The map is made with the hatching style's options (``tones``, ``seed``, ``stroke_width``,
``spacing``, ``cross_from``), so the files hatch like ``"style": "hatching"`` renders with
the same options; the ramp chooses which tone each of its bands lands on.
"""

import json

import numpy as np

from renderer.formats.base import Format, file_stem, grey
from renderer.formats.bundle import zip_files
from renderer.formats.cost import BASE_BYTES, Cost
from renderer.formats.image import _encode_png8
from renderer.formats.options import Option, specs
from renderer.ramp.model import Ramp, sample
from renderer.render import tam
from renderer.render.params import HatchingStyle

MIN_SIZE, MAX_SIZE = 16, 1024
_DEFAULTS = {
    name: HatchingStyle.model_fields[name].default
    for name in ("tones", "seed", "stroke_width", "spacing", "cross_from")
}
_MAP_OPTIONS = ("tones", "size", "stroke_width", "spacing", "cross_from", "seed")


def tonal_art_map(values: dict) -> tam.TonalArtMap:
    return tam.generate(*(values[k] for k in _MAP_OPTIONS))


def tam_cost(values: dict, width: int, ramps: int = 1) -> Cost:
    """``tam.generate`` fills each tone with strokes until its mean ink reaches its target,
    each stroke stamped once into the size² map: its time grows with tones × size² and hardly
    with spacing or stroke width. Measured (this machine, in process): 512² × 6 tones 0.46 s,
    1024² × 6 tones 1.12 s, 1024² × 9 tones at spacing 1 1.07 s; at ~3 ns an operation that is
    at most ~100 operations a texel of each tone, the bound declared here. It holds two
    float64 ink maps and their sum (five size² float64 arrays at once), the float32 tones; the
    atlas, its RGBA copy and the PNG take 12 bytes a texel of each tone."""
    texels = values["size"] * values["size"]
    work = 100 * values["tones"] * texels
    return Cost(BASE_BYTES + 40 * texels + 16 * values["tones"] * texels, work, "size")


def atlas_levels(m: tam.TonalArtMap) -> np.ndarray:
    """(size, tones · size) uint8: 1 − ink, so the atlas shows strokes dark on paper."""
    return np.round((1.0 - m.atlas().astype(np.float64)) * 255.0).astype(np.uint8)


def glsl(stem: str, m: tam.TonalArtMap) -> str:
    n = len(m.tones)
    return f"""\
// shade-table tonal art map {stem}.tam.png: {n} tones of {m.size}x{m.size} texels side by
// side, lightest first; grey = 1 - ink (linear data: upload it without sRGB decoding). Tiles
// abut: sample with GL_NEAREST, or mipmap each tone as its own layer, so filtering never reads
// a neighbouring tone. The hatching style's lookup: ink x {n} picks the two nearest tones.
uniform sampler2D tam_atlas;
const int TAM_TONES = {n};

// Ink of tone t (1 = lightest; 0 is bare paper) at uv (one map per unit, repeating).
float tam_tone(int t, vec2 uv) {{
    if (t <= 0) return 0.0;
    vec2 q = vec2((float(t - 1) + fract(uv.x)) / float(TAM_TONES), fract(uv.y));
    return 1.0 - texture(tam_atlas, q).r;
}}

// ink: 1 - the ramp texel's grey (its sRGB luminance); returns the stroke cover at uv, as
// darkness: mix the sRGB-encoded paper and ink colours by it (tone t's mean is t / TAM_TONES,
// so a band keeps the ramp's tone; a linear-light mix would come out lighter).
float tam_hatch(float ink, vec2 uv) {{
    float x = clamp(ink, 0.0, 1.0) * float(TAM_TONES);
    int lo = int(floor(x));
    return mix(tam_tone(lo, uv), tam_tone(min(lo + 1, TAM_TONES), uv), x - float(lo));
}}
"""


def write_tam(ramp: Ramp, **values) -> bytes:
    m = tonal_art_map(values)
    stem = file_stem(ramp.name)
    n, size = len(m.tones), m.size
    ink = 1.0 - grey(sample(ramp))
    index = {
        "format": "shade-table tonal art map",
        "version": 1,
        "image": f"{stem}.tam.png",
        "size": size,
        "tones": n,
        "layout": "tones side by side, lightest first: tone t (1-based) at x = (t - 1) * size",
        "value": "grey = 1 - ink, 8-bit, linear data (no sRGB decode); ink is darkness "
        "(1 - the sRGB grey): mix paper and ink as sRGB values by it",
        "options": {k: values[k] for k in ("seed", "stroke_width", "spacing", "cross_from")},
        "order": [
            {"tone": t + 1, "x": t * size, "target": float(g), "coverage": float(c)}
            for t, (g, c) in enumerate(zip(m.target, m.coverage, strict=True))
        ],
        "ramp": {
            "name": ramp.name,
            "width": ramp.width,
            "ink": [round(float(v), 6) for v in ink],
            "tone_position": [round(float(v) * n, 6) for v in ink],
        },
    }
    levels = atlas_levels(m)
    rgba = np.dstack([levels, levels, levels, np.full_like(levels, 255)])
    return zip_files(
        {
            f"{stem}.tam.png": _encode_png8(
                rgba, {"Software": "shade-table", "Title": f"{ramp.name or stem} tonal art map"}
            ),
            f"{stem}.tam.json": (json.dumps(index, indent=2) + "\n").encode(),
            f"{stem}.tam.glsl": glsl(stem, m).encode(),
        }
    )


FORMATS = {
    "tam": Format(
        name="tam",
        extension=".tam.zip",
        media_type="application/zip",
        description="the hatching style's tonal art map: a PNG atlas of the tones, a JSON "
        "index (tone order, mean ink of each, the ramp's texels as tone positions) and the "
        "GLSL lookup",
        write=write_tam,
        lossy="not the ramp's colours: its texels as ink amounts (1 − grey) and 8-bit tones",
        options=specs(
            Option(
                "tones",
                "int",
                "hatch textures",
                default=_DEFAULTS["tones"],
                lo=tam.MIN_TONES,
                hi=tam.MAX_TONES,
                cost="bytes and work grow with tones × size²",
            ),
            Option(
                "seed",
                "int",
                "the strokes' random seed",
                default=_DEFAULTS["seed"],
                lo=0,
                hi=2**31 - 1,
            ),
            Option(
                "size",
                "int",
                "texels a side of each tone",
                default=tam.DEFAULT_SIZE,
                lo=MIN_SIZE,
                hi=MAX_SIZE,
                cost="bytes and work grow with tones × size²",
            ),
            Option(
                "stroke_width",
                "float",
                "stroke width, texels",
                default=float(_DEFAULTS["stroke_width"]),
                lo=0.5,
                hi=16,
            ),
            Option(
                "spacing",
                "float",
                "between the first strokes' centres, texels",
                default=float(_DEFAULTS["spacing"]),
                lo=1,
                hi=64,
            ),
            Option(
                "cross_from",
                "int",
                "the tone from which strokes cross, or none",
                default=_DEFAULTS["cross_from"],
                lo=1,
                hi=tam.MAX_TONES,
                nullable=True,
            ),
        ),
        cost=tam_cost,
    ),
}
