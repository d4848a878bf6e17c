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

from renderer.formats.base import Format, FormatError, file_stem, grey, int_option
from renderer.formats.bundle import zip_files
from renderer.formats.image import _encode_png8
from renderer.ramp.model import Ramp, sample
from renderer.render import tam
from renderer.render.params import HatchingStyle

MIN_SIZE, MAX_SIZE = 16, 1024
_DEFAULTS = {
    name: HatchingStyle.model_fields[name].default
    for name in ("tones", "seed", "stroke_width", "spacing", "cross_from")
}


def _float_option(value: object, key: str, lo: float, hi: float) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise FormatError(f"{key} must be a number, got {value!r:.40}", key) from None
    if not lo <= number <= hi:
        raise FormatError(f"{key} must be within {lo:g}..{hi:g}, got {number:g}", key)
    return number


def _cross_from(value: object) -> int | None:
    if value is None or (isinstance(value, str) and value.lower() in ("none", "null", "never")):
        return None
    return int_option({"cross_from": value}, "cross_from", 4, 1, tam.MAX_TONES)


def tonal_art_map(options: dict) -> tam.TonalArtMap:
    return tam.generate(
        int_option(options, "tones", _DEFAULTS["tones"], tam.MIN_TONES, tam.MAX_TONES),
        int_option(options, "size", tam.DEFAULT_SIZE, MIN_SIZE, MAX_SIZE),
        _float_option(
            options.get("stroke_width", _DEFAULTS["stroke_width"]), "stroke_width", 0.5, 16
        ),
        _float_option(options.get("spacing", _DEFAULTS["spacing"]), "spacing", 1, 64),
        _cross_from(options.get("cross_from", _DEFAULTS["cross_from"])),
        int_option(options, "seed", _DEFAULTS["seed"], 0, 2**31 - 1),
    )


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


def write_tam(ramp: Ramp, **options) -> bytes:
    m = tonal_art_map(options)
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
        "options": {
            "seed": int(options.get("seed", _DEFAULTS["seed"])),
            "stroke_width": float(options.get("stroke_width", _DEFAULTS["stroke_width"])),
            "spacing": float(options.get("spacing", _DEFAULTS["spacing"])),
            "cross_from": _cross_from(options.get("cross_from", _DEFAULTS["cross_from"])),
        },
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
        options={
            "tones": f"hatch textures, {tam.MIN_TONES}..{tam.MAX_TONES} (default "
            f"{_DEFAULTS['tones']})",
            "seed": f"the strokes' random seed (default {_DEFAULTS['seed']})",
            "size": f"texels a side of each tone, {MIN_SIZE}..{MAX_SIZE} (default "
            f"{tam.DEFAULT_SIZE})",
            "stroke_width": f"texels, 0.5..16 (default {_DEFAULTS['stroke_width']})",
            "spacing": f"between the first strokes' centres, 1..64 (default "
            f"{_DEFAULTS['spacing']})",
            "cross_from": f"the tone from which strokes cross, or none (default "
            f"{_DEFAULTS['cross_from']})",
        },
    ),
}
