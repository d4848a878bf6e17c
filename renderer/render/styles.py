"""The render styles, declared once: one ``StyleSpec`` per kind of ``style`` (the request's
union on ``kind``, renderer/render/params.py), saying all the GL pipeline asks of it: its
model, its composite uniforms, the texture it samples and what that costs, the extra G-buffer
channel its geometry pass writes, and its GLSL chunk (renderer/shaders/style_<kind>.glsl).

The composite's ``STYLE`` and a ``#define STYLE_<KIND> <code>`` for every kind are generated
from ``SPECS`` (``defines``), so the shaders say ``#if STYLE == STYLE_HATCHING`` and never a
number. Every style reads the ramp texel at u: the colour (cel, matcap), its luminance as an
amount of ink (halftone, hatching) or its alpha as the share of a shadow texture (textured).

Adding a style: its model in params.py's style section (and the ``Style`` union), its spec
here, its GLSL chunk. tests/test_styles_registry.py checks that every kind has a spec and that
no shader names a style by its number.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from renderer.ramp.color import linear_to_srgb, srgb_to_linear
from renderer.render import params as p
from renderer.render import pattern, tam

#: what the geometry pass writes into the G-buffer's extra channel (``gbuffer.glsl`` g_aux)
AUX_NONE, AUX_UV, AUX_NORMAL = 0, 1, 2
#: the textured style's built-in shadow textures, by their index in style_textured.glsl
PATTERNS = ("hatch", "crosshatch", "dots", "paper")
#: style_textured.glsl's u_pattern for an image given as ``style.image``
IMAGE_PATTERN = len(PATTERNS)
#: the built-in patterns' shapes at full shadow (alpha 0), as shares of the period: the half
#: width of a hatch (and crosshatch) line (at least half an output pixel), a dot's radius,
#: and the paper grain's deepest ink; ``pattern_coverage`` is the mean ink they make
LINE_HALF_WIDTH, DOT_RADIUS, GRAIN_INK = 0.15, 0.3, 0.6
#: texels a side of the hatching style's tonal art map (one texel an output pixel on screen)
TAM_SIZE = 256
#: the halftone's spot-function threshold for each ink amount k / (N - 1)
THRESHOLDS = 33

#: the render process's peak bytes per texel of making and holding a style's texture,
#: measured as the peak RSS of a fresh process over ``texture`` and the float32 copy uploaded:
#: a matcap of side 1024 +157 MiB, 2048 +589 MiB, 4096 +2,353 MiB (147 bytes a texel: the
#: float64 normals, N·L, indices and texels of renderer/formats/matcap.py, then linear float32)
MATCAP_BYTES_PER_TEXEL = 160
#: the tonal art map: float64 ink of two directions and the tones being made, then the
#: float32 tones and their mipmaps (9 tones at spacing 1: +10 MiB)
TAM_BYTES = 12 * 8 * TAM_SIZE * TAM_SIZE
TAM_BYTES_PER_TONE = 2 * 4 * TAM_SIZE * TAM_SIZE
#: an image's pixels decoded: 8-bit RGBA, float32 RGBA, its float64 linear copy (and
#: srgb_to_linear's temporaries), the float64 luminance, grey and ink, the float32 ink.
#: Measured: a 1024² JPEG (0.9 MB) +119 MiB, 119 bytes a pixel
IMAGE_BYTES_PER_PIXEL = 128

Uniforms = dict[str, object]


@dataclass(frozen=True)
class StyleSpec:
    """What one kind of style asks of the pipeline.

    ``uniforms(style, aux)``: its composite uniforms (sizes in output pixels; the shader
    scales by the supersampling factor itself; ``aux`` what the G-buffer's aux channel holds
    for this render). ``texture(style, params, table)``: (key, data) of the texture it
    samples as ``sampler`` (texture unit 3), or None; ``texture_bytes(style)``: the render process's
    memory for making and holding it, known from the request alone, blamed on
    ``cost_field``. ``aux(style, has_uv)``: what the geometry pass writes into g_aux.
    ``glsl``: the chunk (in renderer/shaders) that defines its ``style_look``; None: cel's
    own look in composite.frag."""

    kind: str
    model: type  # its pydantic model, a member of params.py's Style union
    glsl: str | None
    uniforms: Callable[[Any, int], Uniforms] = lambda style, aux: {}
    sampler: str | None = None
    texture: Callable[[Any, Any, np.ndarray], tuple[tuple, np.ndarray] | None] | None = None
    texture_bytes: Callable[[Any], int] = lambda style: 0
    cost_field: str = "style"
    aux: Callable[[Any, bool], int] = lambda style, has_uv: AUX_NONE


def _rotation(degrees: float) -> tuple[float, float, float, float]:
    a = np.radians(degrees)
    c, s = float(np.cos(a)), float(np.sin(a))
    return (c, s, -s, c)  # column-major mat2: rotates screen coordinates by -angle


def _rgb(hex_color: str) -> tuple[float, float, float]:
    r, g, b = (float(c) for c in p.linear_rgb(hex_color))
    return (r, g, b)


def _inked(style, *, paper: bool = True) -> Uniforms:
    """styles.glsl's common uniforms: the ink (and paper) colours and the pattern's turn."""
    out: Uniforms = {"u_ink": _rgb(style.ink)}
    if paper:
        out["u_paper"] = _rgb(style.paper)
    out["u_rotation"] = _rotation(style.angle)
    return out


# --- halftone ------------------------------------------------------------------------------


def _halftone_uniforms(style, aux: int) -> Uniforms:
    return _inked(style) | {
        "u_cell": float(style.cell),
        "u_thresholds": tuple(float(t) for t in halftone_thresholds()),
    }


# --- hatching ------------------------------------------------------------------------------


def _hatching_uniforms(style, aux: int) -> Uniforms:
    return _inked(style) | {
        "u_tam_space": int(aux == AUX_UV),
        "u_tones": style.tones,
        "u_blend": int(style.blend),
        "u_tam_size": float(TAM_SIZE),
        "u_tam_scale": float(style.scale),
    }


def tonal_art_map(style) -> tam.TonalArtMap:
    """The hatching style's map (generated once per set of options, then cached)."""
    return tam.generate(
        style.tones, TAM_SIZE, style.stroke_width, style.spacing, style.cross_from, style.seed
    )


def _hatching_texture(style, params, table) -> tuple[tuple, np.ndarray]:
    """The tonal art map as (tones, size, size) ink: a texture array."""
    key = ("tam", style.tones, style.stroke_width, style.spacing, style.cross_from, style.seed)
    return key, tonal_art_map(style).tones


def _hatching_aux(style, has_uv: bool) -> int:
    # strokes that stick to the surface need its texture coordinates
    return AUX_UV if style.space == "texture" and has_uv else AUX_NONE


# --- textured ------------------------------------------------------------------------------


def _textured_uniforms(style, aux: int) -> Uniforms:
    return _inked(style, paper=False) | {
        "u_pattern": IMAGE_PATTERN if style.image else PATTERNS.index(style.pattern),
        "u_period": float(style.period),
        "u_line": LINE_HALF_WIDTH,
        "u_dot": DOT_RADIUS,
        "u_grain": GRAIN_INK,
    }


def pattern_coverage(pattern: str, period: float) -> float:
    """The mean ink (darkness, 1 − the sRGB grey) of a built-in pattern at full shadow (alpha
    0), ``period`` output pixels a tile. At shadow s = 1 − alpha the textured style inks s of
    it (style_textured.glsl: lines s as wide, dots s the area), so a texel's darkness there is
    s × this. Measured on renders by tests/test_styles_tone.py."""
    line = min(2.0 * max(0.5, LINE_HALF_WIDTH * period) / period, 1.0)  # a line's share
    return {
        "hatch": line,
        "crosshatch": 1.0 - (1.0 - line) ** 2,
        "dots": float(np.pi) * min(DOT_RADIUS, 0.5) ** 2,
        "paper": GRAIN_INK * 0.5,  # value noise of uniform corners averages ½
    }[pattern]


def _textured_texture(style, params, table) -> tuple[tuple, np.ndarray] | None:
    """An image's ink as (h, w), tiled; the built-in patterns are computed in the shader."""
    file = style.image_file()
    if file is None:
        return None
    own = pattern_image(file)
    return ("image", own.digest), own.ink


def _textured_bytes(style) -> int:
    file = style.image_file()
    return 0 if file is None else file.size[0] * file.size[1] * IMAGE_BYTES_PER_PIXEL


# --- matcap --------------------------------------------------------------------------------


def _matcap_texture(style, params, table) -> tuple[tuple, np.ndarray]:
    """The sphere map of ``table`` (W, 4 sRGB) as (size, size, 4) linear texels, bottom row
    first (GL's v up)."""
    from renderer.formats import matcap as matcap_format  # the render process's, not the API's

    light = matcap_format.parse_light(params.light.direction)
    key: tuple = ("matcap", style.size, tuple(light), params.mapping, table.tobytes())
    image = matcap_format.matcap(table, style.size, light, params.mapping)
    lin = np.array(image, dtype=np.float32)
    lin[..., :3] = srgb_to_linear(np.clip(lin[..., :3], 0.0, 1.0))
    return key, lin[::-1]


# --- the registry --------------------------------------------------------------------------

#: every style, in code order (cel is 0: the composite compiles no style code for it)
SPECS: dict[str, StyleSpec] = {
    spec.kind: spec
    for spec in (
        StyleSpec("cel", p.CelStyle, None),
        StyleSpec("halftone", p.HalftoneStyle, "style_halftone.glsl", _halftone_uniforms),
        StyleSpec(
            "hatching",
            p.HatchingStyle,
            "style_hatching.glsl",
            _hatching_uniforms,
            "u_tam",
            _hatching_texture,
            lambda style: TAM_BYTES + style.tones * TAM_BYTES_PER_TONE,
            "style.tones",
            _hatching_aux,
        ),
        StyleSpec(
            "textured",
            p.TexturedStyle,
            "style_textured.glsl",
            _textured_uniforms,
            "u_image",
            _textured_texture,
            _textured_bytes,
            "style.image",
        ),
        StyleSpec(
            "matcap",
            p.MatcapStyle,
            "style_matcap.glsl",
            sampler="u_matcap",
            texture=_matcap_texture,
            texture_bytes=lambda style: style.size * style.size * MATCAP_BYTES_PER_TEXEL,
            cost_field="style.size",
            aux=lambda style, has_uv: AUX_NORMAL,
        ),
    )
}
#: the composite shader's STYLE define for each kind
CODES = {kind: code for code, kind in enumerate(SPECS)}


def spec(style) -> StyleSpec:
    return SPECS[style.kind]


def code(style) -> int:
    return CODES[style.kind]


def defines(kind: str) -> dict[str, int]:
    """The composite's style defines for a style ``kind``: ``STYLE_<KIND>`` for every kind,
    and ``STYLE``, this one's code."""
    return {f"STYLE_{k.upper()}": c for k, c in CODES.items()} | {"STYLE": CODES[kind]}


def aux(style, has_uv: bool) -> int:
    """The extra G-buffer channel a style reads: texture coordinates for strokes that stick to
    the surface, the view-space normal for a matcap, or none."""
    return spec(style).aux(style, has_uv)


def uniforms(style, aux: int = AUX_NONE) -> Uniforms:
    """The composite uniforms of a style (sizes in output pixels; the shader scales by the
    supersampling factor itself), its texture's sampler on unit 3 included."""
    own = spec(style)
    return own.uniforms(style, aux) | ({own.sampler: 3} if own.sampler else {})


def texture(params, table: np.ndarray) -> tuple[tuple, np.ndarray] | None:
    """(key, data) of the texture a render's style samples, or None: (layers, h, w) ink is a
    texture array, (h, w) ink a tiled texture, (h, w, 4) colour a clamped one."""
    make = spec(params.style).texture
    return None if make is None else make(params.style, params, table)


def texture_bytes(style) -> int:
    """What making and holding the style's texture costs the render process, in bytes."""
    return spec(style).texture_bytes(style)


@dataclass(frozen=True)
class PatternImage:
    """The textured style's image as ink: (h, w) float32, 1 − its grey (the sRGB luminance
    an artist sees) × its alpha, bottom row first (GL's v up)."""

    digest: str  # sha-256 of the data URL: the uploaded texture's key
    ink: np.ndarray
    size: tuple[int, int]  # width, height


@lru_cache(maxsize=4)
def pattern_image(file: pattern.PatternFile) -> PatternImage:
    """Decode a style image's file (checked from its header when the request was validated,
    renderer/render/pattern.py) into ink. Here, in the render process, and cached by
    content, so a sheet or turntable decodes one image once.

    Raises ``ParamsError`` naming ``style.image`` for damaged or truncated pixel data."""
    from PIL import Image  # the render process decodes; validating a request does not

    try:
        image = Image.open(io.BytesIO(file.data), formats=[file.kind])
        rgba = np.asarray(image.convert("RGBA"), dtype=np.float32) / 255.0
    except Exception:  # truncated or damaged pixel data (Pillow raises several types)
        raise p.ParamsError(f"damaged or truncated {file.kind} image", "style.image") from None
    luminance = srgb_to_linear(rgba[..., :3]) @ np.array([0.2126, 0.7152, 0.0722], np.float32)
    grey = linear_to_srgb(np.clip(luminance, 0.0, 1.0))
    ink = ((1.0 - grey) * rgba[..., 3]).astype(np.float32)
    h, w = ink.shape
    return PatternImage(file.digest, np.ascontiguousarray(ink[::-1]), (w, h))


def spot(fx: np.ndarray, fy: np.ndarray) -> np.ndarray:
    """The halftone spot function over one cell (f in [-½, ½]²): 0 at the centre, 1 at the
    corners. A round dot that grows into a checkerboard at half ink, then into paper dots.
    ``styles.glsl`` computes the same."""
    return 0.5 - 0.25 * (np.cos(2 * np.pi * fx) + np.cos(2 * np.pi * fy))


@lru_cache(maxsize=1)
def halftone_thresholds() -> np.ndarray:
    """(THRESHOLDS,) spot thresholds t_k with area{spot < t_k} = k / (THRESHOLDS - 1): the
    shader inks where spot < t(ink), so a cell's ink share is the ramp's ink amount (dark ->
    big dots), not the spot function's own non-linear growth."""
    n = 512
    f = (np.arange(n) + 0.5) / n - 0.5
    values = np.sort(spot(f[None, :], f[:, None]).ravel())
    k = np.linspace(0.0, 1.0, THRESHOLDS)
    return np.quantile(values, k).astype(np.float32)
