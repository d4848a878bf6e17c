"""What EEVEE shows for the ``blender`` export (renderer/formats/blender.py) under the light
its header states, as a function of N·L: the ``blender`` render target's shade.

The exported material gives the ColorRamp (or, past 32 stops, the table image) the factor
max(N·L, 0); what EEVEE then does, from Blender's source:

- ColorRamp in RGB colour mode, on the GPU (``node_shader_color_ramp.cc``): with at most two
  elements the ``valtorgb_opti_*`` functions (constant: the second colour where fac > the
  larger position; linear and ease: the two colours mixed over their span, clamped); with
  more, ``BKE_colorband_evaluate`` tabulated at i/256 for i = 0..256 (``CM_TABLE`` + 1) in an
  RGBA16F texture, read with ``texelFetch(floor(fac·256))`` for Constant and linearly between
  the 257 samples otherwise (Blender 4's ``compute_color_map_coordinate``; Blender 3's
  ``texture(fac)`` sits half a sample, 1/514 of the factor, off that).
- the elements' sRGB decode (``ENCODING`` "srgb"), Emission, then the Standard view transform:
  the sRGB encode back, so an ``srgb`` ramp shows the ColorRamp's own numbers and a ``linear``
  one the sRGB encoding of its linear-light mix.
- past 32 stops the table image: texel floor(fac·W), 8-bit (the packed PNG), Closest.
"""

from __future__ import annotations

import numpy as np

from renderer.formats import blender
from renderer.ramp.color import linear_to_srgb
from renderer.ramp.model import Ramp

#: Blender's CM_TABLE: the GPU ColorRamp is tabulated at i / CM_TABLE, i = 0..CM_TABLE
CM_TABLE = 256


def colorband(interpolation: str, positions: np.ndarray, colors: np.ndarray, fac) -> np.ndarray:
    """``BKE_colorband_evaluate`` in RGB colour mode: the (n, 4) colours at ``fac`` of the
    elements (``positions`` ascending, float32 as Blender stores them; ``colors`` (k, 4))."""
    pos = np.asarray(positions, dtype=np.float32).astype(np.float64)
    col = np.asarray(colors, dtype=np.float32).astype(np.float64)
    x = np.asarray(fac, dtype=np.float32).astype(np.float64)
    k = len(pos)
    if k == 1:
        return np.repeat(col[:1], len(x), axis=0)
    # a: the first element whose position is greater than fac (k: none)
    a = np.searchsorted(pos, x, side="right")
    # The pair around fac (cbd2 left, cbd1 right); past the ends a copy of the end element at
    # position 0 (before the first) or 1 (after the last).
    left = np.clip(a - 1, 0, k - 1)
    right = np.clip(a, 0, k - 1)
    lpos = np.where(a == 0, 0.0, pos[left])
    rpos = np.where(a == k, 1.0, pos[right])
    lcol, rcol = col[left], col[right]
    if interpolation == "CARDINAL":
        return _cardinal(a, k, pos, col, x, lpos, rpos)
    if interpolation == "CONSTANT":
        out = lcol.copy()
    else:
        span = lpos - rpos
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(span != 0, (x - rpos) / span, np.where(a != k, 0.0, 1.0))
        if interpolation == "EASE":
            t = 3.0 * t * t - 2.0 * t * t * t
        t = t[:, None]
        out = (1.0 - t) * rcol + t * lcol  # t is the weight of the left element
    # before the first element and after the last: the end colours
    out[x <= pos[0]] = col[0]
    out[a == k] = col[-1]
    return out


def _cardinal(a, k, pos, col, x, lpos, rpos) -> np.ndarray:
    """Blender's CARDINAL: ``key_curve_position_weights`` with tension 0.71 over the four
    elements around fac, no early-out at the ends, clamped to [0, 1]."""
    span = lpos - rpos
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(span != 0, (x - rpos) / span, np.where(a != k, 0.0, 1.0))
    t = np.clip(t, 0.0, 1.0)
    c1 = np.clip(a, 0, k - 1)  # right (a == k: the last, at 1)
    c2 = np.clip(a - 1, 0, k - 1)  # left (a == 0: the first, at 0)
    c0 = np.where(a >= k - 1, c1, a + 1)
    c3 = np.where(a < 2, c2, a - 2)
    fc = 0.71
    t2, t3 = t * t, t * t * t
    w0 = -fc * t3 + 2.0 * fc * t2 - fc * t
    w1 = (2.0 - fc) * t3 + (fc - 3.0) * t2 + 1.0
    w2 = (fc - 2.0) * t3 + (3.0 - 2.0 * fc) * t2 + fc * t
    w3 = fc * t3 - fc * t2
    out = w3[:, None] * col[c3] + w2[:, None] * col[c2] + w1[:, None] * col[c1]
    out += w0[:, None] * col[np.clip(c0, 0, k - 1)]
    return np.clip(out, 0.0, 1.0)


def eevee_color_ramp(
    interpolation: str, positions: np.ndarray, colors: np.ndarray, fac
) -> np.ndarray:
    """The ColorRamp node's colour at ``fac`` as EEVEE's shader computes it (see above)."""
    x = np.clip(np.asarray(fac, dtype=np.float64), 0.0, 1.0)
    pos = np.asarray(positions, dtype=np.float32).astype(np.float64)
    col = np.asarray(colors, dtype=np.float32).astype(np.float64)
    if len(pos) == 2 and interpolation in ("CONSTANT", "LINEAR", "EASE"):
        if interpolation == "CONSTANT":
            return np.where((x > max(pos[0], pos[1]))[:, None], col[1], col[0])
        span = pos[1] - pos[0]
        if span == 0:
            t = (x >= pos[0]).astype(np.float64)
        else:
            t = np.clip((x - pos[0]) / span, 0.0, 1.0)
        if interpolation == "EASE":
            t = t * t * (3.0 - 2.0 * t)
        return col[0] + (col[1] - col[0]) * t[:, None]
    samples = np.arange(CM_TABLE + 1, dtype=np.float64) / CM_TABLE
    table = colorband(interpolation, pos, col, samples).astype(np.float16).astype(np.float64)
    s = x * CM_TABLE
    if interpolation == "CONSTANT":
        return table[np.floor(s).astype(np.int64)]
    i0 = np.minimum(np.floor(s).astype(np.int64), CM_TABLE - 1)
    f = (s - i0)[:, None]
    return table[i0] * (1.0 - f) + table[i0 + 1] * f


def shade(ramp: Ramp, ndl) -> np.ndarray:
    """What EEVEE shows (sRGB, (n, 4), alpha 1: Emission is opaque) where max(N·L, 0) is
    ``ndl``, for the material the ``blender`` export of ``ramp`` builds."""
    x = np.clip(np.asarray(ndl, dtype=np.float64), 0.0, 1.0)
    interpolation, encoding, points = blender.elements(ramp)
    colors = np.array([c for _, c in points], dtype=np.float64)
    if interpolation == blender.IMAGE:
        texels = np.round(np.clip(colors, 0.0, 1.0) * 255.0) / 255.0  # the packed 8-bit PNG
        rgb = texels[np.minimum(np.floor(x * len(texels)).astype(np.int64), len(texels) - 1)]
    else:
        positions = np.array([p for p, _ in points], dtype=np.float64)
        rgb = eevee_color_ramp(interpolation, positions, colors, x)
    rgb = np.clip(rgb[:, :3], 0.0, 1.0)
    if encoding == "linear":
        rgb = linear_to_srgb(rgb)  # the Standard view transform's encode
    return np.c_[rgb, np.ones(len(rgb))]
