"""Preview as the engine: what three.js, Godot, Unity, Blender or plain GL do with the exported
file, as a lookup the composite pass reads instead of the canonical table, and the drift between the
two renders.

Every engine's shade is a function of N·L alone, so it can be tabulated over the G-buffer's u
(``max(N·L, 0)`` or ``0.5·N·L + 0.5``, the render's ``mapping``): per fine texel of u, N·L, the
engine's own index into its strip (three.js and Unity: half-Lambert; Godot and GL: clamped),
and the strip sampled as the engine samples it. The fine table is ``FINE`` times the ramp's
width, so edges on the ramp's texel grid (all that nearest sampling makes) stay exactly there.

The strips are the bundle's files (renderer/formats/bundle.py), rebuilt from the table:
  three  W×1, the table resampled for half-Lambert, its grey in every channel; three reads red
  unity  max(W, 256) wide, resampled for half-Lambert, colour
  godot  the ``.tres``: Godot bakes GradientTexture1D texel i at offset i/(W−1); the writer
         moves the offsets so that bake lands on our texels, so the baked texels are the
         table (8-bit, as GradientTexture1D stores them)
  gl     the float strip, nearest, clamped: the canonical table itself
all 8-bit but gl's (each engine's ``Preview`` in renderer/render/engines.py). ``importer``:
``as_bundled`` samples them as the bundle's import settings say (nearest, clamped, no
mipmaps); ``engine_default`` as the engine's default import does (its ``default_import``):
bilinear, with mipmaps, and the engine's default wrap. Mipmaps depend on the screen-space
rate of the index, so the lookup has a row per mip level and the composite picks the level
from the G-buffer's fwidth(u). VRAM compression (Godot's Detect 3D, Unity's default)
is not reproduced.

Blender has no strip: its material evaluates the ramp's own stops in a ColorRamp node (past 32
stops, an image of the table), under the light the script's header states (one Sun of
strength 1, the factor normalised to max(N·L, 0)); its lookup is that shade over u
(renderer/render/colorband.py), so it needs the ramp itself, which the job sets on the
target (``Target.ramp``). It has no texture import: ``importer`` is always ``as_bundled``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from renderer.formats.base import grey
from renderer.ramp.color import linear_to_srgb, srgb_to_linear
from renderer.ramp.model import Ramp
from renderer.render import colorband
from renderer.render.engines import AS_BUNDLED, ENGINES, preview

FINE = 16
MAX_FINE_WIDTH = 4096
#: a pixel differs when a channel differs by more than this many 8-bit levels
DIFFERS = 1
#: neighbouring pixels further apart than this many levels lie on a band edge
EDGE_STEP = 2


@dataclass(frozen=True)
class Lookup:
    """``rows``: (R, Wf, 4) sRGB, indexed by G-buffer u at floor(u·Wf). Row 0 is the
    magnification lookup; rows 1.. (when mipmapped) mip level l's minification lookup, l = row
    − 1. ``lod_scale``: the engine's strip texels per unit of u (level = log2(fwidth(u) ×
    supersample × lod_scale)); ``mip_linear``: blend two levels (…_MIPMAP_LINEAR)."""

    rows: np.ndarray
    lod_scale: float
    mip_linear: bool


def _strip(table: np.ndarray, engine: str) -> tuple[np.ndarray, bool]:
    """The engine's strip from the (W, 4) sRGB table (its ``Preview``: resampled for
    half-Lambert, widened, grey, 8-bit), and whether it is indexed half-Lambert."""
    t = np.asarray(table, dtype=np.float64)
    w = len(t)
    model = preview(engine)[1]
    strip = t
    if model.half_lambert:
        width = max(w, model.min_width)
        u = np.maximum(2.0 * (np.arange(width) + 0.5) / width - 1.0, 0.0)
        strip = t[np.minimum((u * w).astype(np.int64), w - 1)]
    if model.red_only:
        g = grey(strip)
        strip = np.c_[g, g, g, np.ones(len(g))]
    if model.eight_bit:
        strip = np.round(strip * 255.0) / 255.0
    return strip, model.half_lambert


def _sample(strip: np.ndarray, c: np.ndarray, filt: str, wrap: str) -> np.ndarray:
    """``strip`` (n, 4) at coordinates ``c`` in [0, 1], GL's way: nearest floor(c n), or
    linear between texel centres; wrap clamp or repeat."""
    n = len(strip)
    x = c * n
    if filt == "nearest":
        i = np.floor(x).astype(np.int64)
        i = np.mod(i, n) if wrap == "repeat" else np.clip(i, 0, n - 1)
        return strip[i]
    x = x - 0.5
    i0 = np.floor(x).astype(np.int64)
    f = (x - i0)[:, None]
    i1 = i0 + 1
    if wrap == "repeat":
        i0, i1 = np.mod(i0, n), np.mod(i1, n)
    else:
        i0, i1 = np.clip(i0, 0, n - 1), np.clip(i1, 0, n - 1)
    # Filtering is in linear light: the engines' textures are sRGB, decoded before filtering.
    lin = _to_linear(strip)
    return _to_srgb(lin[i0] * (1.0 - f) + lin[i1] * f)


def _to_linear(t: np.ndarray) -> np.ndarray:
    return np.c_[srgb_to_linear(np.clip(t[:, :3], 0.0, 1.0)), t[:, 3]]


def _to_srgb(t: np.ndarray) -> np.ndarray:
    return np.c_[linear_to_srgb(np.clip(t[:, :3], 0.0, 1.0)), t[:, 3]]


def _mips(strip: np.ndarray) -> list[np.ndarray]:
    """Level 0 and each half-width level down to one texel (box filter in linear light, as
    glGenerateMipmap and the engines' importers do)."""
    levels = [strip]
    lin = _to_linear(strip)
    while len(lin) > 1:
        if len(lin) % 2:
            lin = np.r_[lin, lin[-1:]]
        lin = 0.5 * (lin[0::2] + lin[1::2])
        levels.append(_to_srgb(lin))
    return levels


def lookup(
    table: np.ndarray, engine: str, importer: str, mapping: str, ramp: Ramp | None = None
) -> Lookup:
    """The engine's shade over the G-buffer's u, for a render with ``mapping``; ``ramp``
    (the table's ramp) for an engine that evaluates its stops (``Preview.color_ramp``)."""
    w = len(table)
    if preview(engine)[1].color_ramp:
        if ramp is None:
            raise ValueError(f"the {ENGINES[engine].title} preview reads the ramp's stops")
        # As fine as the lookup may be (a multiple of W, so the table image's texel edges
        # stay on it): the ColorRamp is continuous in N·L.
        fine = w * max(1, MAX_FINE_WIDTH // w)
        u = (np.arange(fine) + 0.5) / fine
        ndl = u if mapping == "clamped" else 2.0 * u - 1.0
        shade = colorband.shade(ramp, np.maximum(ndl, 0.0))[None]
        return Lookup(shade.astype(np.float32), float(fine), False)
    strip, hl = _strip(table, engine)
    fine = w * max(1, min(FINE, MAX_FINE_WIDTH // w))
    u = (np.arange(fine) + 0.5) / fine
    ndl = u if mapping == "clamped" else 2.0 * u - 1.0
    c = 0.5 * ndl + 0.5 if hl else np.maximum(ndl, 0.0)
    dc_du = 0.5 if hl else 1.0
    if mapping != "clamped":
        dc_du *= 2.0
    mag, minify, wrap = _import(engine, importer)
    rows = [_sample(strip, c, mag, wrap)]
    mip_linear = False
    if minify is not None:
        within, between = minify
        rows += [_sample(level, c, within, wrap) for level in _mips(strip)]
        mip_linear = between == "linear"
    return Lookup(np.stack(rows).astype(np.float32), dc_du * len(strip), mip_linear)


def _import(engine: str, importer: str) -> tuple[str, tuple[str, str] | None, str]:
    how = AS_BUNDLED if importer == "as_bundled" else preview(engine)[2]
    if how is None:
        raise ValueError(f"{ENGINES[engine].title} imports no texture")
    return how.mag, how.mipmaps, how.wrap


def describe_import(engine: str, importer: str) -> str:
    if preview(engine)[1].color_ramp:
        return (
            "as bundled (the script's ColorRamp, or its table image past 32 stops, in EEVEE "
            "under one Sun of strength 1, Standard view transform)"
        )
    if importer == "as_bundled":
        return "as bundled (nearest, clamped, no mipmaps)"
    _, mipmaps, wrap = _import(engine, importer)
    assert mipmaps is not None  # every engine's default import mipmaps
    within, between = mipmaps
    minified = "bilinear" if within == "linear" else "nearest"
    levels = "blended" if between == "linear" else "the nearest"
    return (
        f"the engine's default import (bilinear, mipmaps: {minified} within a level, "
        f"{levels} level; {wrap})"
    )


def drift(canonical: np.ndarray, target: np.ndarray, engine: str, importer: str) -> dict:
    """The target render against the canonical one (both (h, w, 4) uint8): the share of
    pixels that differ, and the largest band-edge shift: how far (px) an edge pixel of either
    image lies from the nearest edge pixel of the other."""
    a, b = canonical.astype(np.int16), target.astype(np.int16)
    differs = np.abs(a - b).max(axis=2) > DIFFERS
    share = float(differs.mean())
    shift = 0.0
    ea, eb = _edges(a), _edges(b)
    if ea.any() and eb.any():
        to_a = ndimage.distance_transform_edt(~ea)
        to_b = ndimage.distance_transform_edt(~eb)
        shift = float(max(to_a[eb].max(), to_b[ea].max()))
    elif ea.any() or eb.any():
        shift = float(max(a.shape[:2]))
    shift = round(shift, 2)
    name = ENGINES[engine].title
    how = describe_import(engine, importer)
    if shift <= 1.0:
        edges = f"band edges within {shift:g} px of ours"
    else:
        edges = f"band edges moved or blurred up to {shift:g} px from ours"
    return {
        "engine": engine,
        "importer": importer,
        "max_edge_shift_px": shift,
        "differing_share": round(share, 4),
        "summary": f"{name}, {how}: {edges}; {100 * share:.1f}% of pixels differ",
    }


def _edges(img: np.ndarray) -> np.ndarray:
    """Pixels that differ from a right or lower neighbour by more than EDGE_STEP levels (both
    of the pair are marked)."""
    e = np.zeros(img.shape[:2], dtype=bool)
    dx = np.abs(img[:, 1:] - img[:, :-1]).max(axis=2) > EDGE_STEP
    dy = np.abs(img[1:] - img[:-1]).max(axis=2) > EDGE_STEP
    e[:, 1:] |= dx
    e[:, :-1] |= dx
    e[1:] |= dy
    e[:-1] |= dy
    return e
