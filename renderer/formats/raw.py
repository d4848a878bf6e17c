"""Float texels for code: ``bin`` (raw little-endian float32, what ``glTexImage1D(GL_TEXTURE_1D,
0, GL_RGBA32F, W, 0, GL_RGBA, GL_FLOAT, data)`` takes) and ``npy`` (numpy ``(W, C)`` float32).

``encoding=srgb`` (default) writes the table as every other format does; ``encoding=linear``
decodes the colour channels to linear light, which is what a float texture needs when the shader
multiplies it with colours in linear light (float formats have no sRGB decode in hardware).
"""

import io

import numpy as np

from renderer.formats.base import Format, texels
from renderer.formats.options import ENCODING, MAPPING, Option, specs
from renderer.ramp.model import Ramp


def _texels(ramp: Ramp, channels: str, encoding: str, mapping: str) -> np.ndarray:
    table = texels(ramp, mapping, encoding)
    return np.ascontiguousarray(table[:, : int(channels)], dtype="<f4")


def write_bin(
    ramp: Ramp, channels: str = "4", encoding: str = "srgb", mapping: str = "clamped"
) -> bytes:
    """W × channels little-endian float32, texel by texel, no header."""
    return _texels(ramp, channels, encoding, mapping).tobytes()


def write_npy(
    ramp: Ramp, channels: str = "4", encoding: str = "srgb", mapping: str = "clamped"
) -> bytes:
    """``np.load`` gives a (W, channels) float32 array."""
    out = io.BytesIO()
    np.save(out, _texels(ramp, channels, encoding, mapping), allow_pickle=False)
    return out.getvalue()


_OPTIONS = specs(
    Option("channels", "choice", "3 (RGB) or 4 (RGBA)", default="4", choices=("4", "3")),
    ENCODING,
    MAPPING,
)

FORMATS = {
    "bin": Format(
        name="bin",
        extension=".bin",
        media_type="application/octet-stream",
        description="raw little-endian float32 texels (RGB or RGBA), as glTexImage1D(..., "
        "GL_FLOAT) takes them; no header",
        write=write_bin,
        lossy="no header: the reader must know width, channels and encoding",
        options=_OPTIONS,
    ),
    "npy": Format(
        name="npy",
        extension=".npy",
        media_type="application/octet-stream",
        description="numpy .npy array, (W, C) float32",
        write=write_npy,
        options=_OPTIONS,
    ),
}
