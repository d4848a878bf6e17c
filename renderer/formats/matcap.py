"""The ``matcap`` format: the ramp as a sphere map (a "matcap", Lander's Figures 3-4: the
cartoon environment map he set aside). At the pixel for view-space unit normal n it holds
the ramp's table at u = max(N·L, 0) (or half-Lambert), in the layout three.js
``MeshMatcapMaterial`` and Blender's matcaps read: uv = n.xy · 0.5 + 0.5, v up (the PNG's top
row is n.y = 1). Outside the disk each pixel repeats the rim (the normal (x, y, 0) scaled to
unit length), so filtering at the edge does not pull in a border colour.

What it gives up: the light is baked in view space, so it turns with the camera.
"""

from collections.abc import Iterable

import numpy as np

from renderer.errors import FormatError
from renderer.formats.base import Format, parse_float
from renderer.formats.cost import BASE_BYTES, Cost
from renderer.formats.image import _encode_png8
from renderer.formats.options import MAPPING, Option, OptionError, specs
from renderer.ramp.model import Ramp, sample

MIN_SIZE, MAX_SIZE, DEFAULT_SIZE = 16, 4096, 256
#: rows of the sphere worked out at once: float64 normals for 64 rows of 4096 are 6 MiB, where
#: the whole 4096² map at once was 1 GB
_BAND = 64


def parse_light(value: object) -> np.ndarray:
    """``"1,0,0"`` (or a sequence of three numbers) -> a unit (3,) vector."""
    if isinstance(value, str):
        parts: list[object] = list(value.split(","))
    elif isinstance(value, Iterable):
        parts = list(value)
    else:  # a lone number: the count check below names it
        parts = [value]
    if len(parts) != 3:
        raise FormatError(f"give three numbers x,y,z, got {str(value)!r:.40}", "light")
    v = np.array([parse_float(str(p).strip(), "light") for p in parts], dtype=np.float64)
    length = float(np.linalg.norm(v))
    if length < 1e-9:
        raise FormatError("must not be the zero vector", "light")
    return v / length


def normals(size: int, top: int = 0, bottom: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(rows, size, 3) view-space unit normals at the pixel centres of rows ``top`` to
    ``bottom`` (default: all of them), top row first, and the mask of the pixels inside the
    disk."""
    c = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x, y = np.meshgrid(c, -c[top:bottom])
    rr = x * x + y * y
    inside = rr <= 1.0
    scale = np.where(inside, 1.0, 1.0 / np.sqrt(np.maximum(rr, 1e-12)))
    x, y = x * scale, y * scale
    z = np.sqrt(np.clip(1.0 - x * x - y * y, 0.0, None))
    return np.stack([x, y, z], -1), inside


def matcap(table: np.ndarray, size: int, light, mapping: str = "clamped") -> np.ndarray:
    """(size, size, 4) texels of ``table`` (W, 4): texel floor(u W) at each pixel's normal."""
    table = np.asarray(table)
    out = np.empty((size, size, table.shape[1]), dtype=table.dtype)
    for top in range(0, size, _BAND):
        out[top : top + _BAND] = _band(table, size, light, mapping, top)
    return out


def _band(table: np.ndarray, size: int, light, mapping: str, top: int) -> np.ndarray:
    n, _ = normals(size, top, min(top + _BAND, size))
    ndl = n @ np.asarray(light, dtype=np.float64)
    u = 0.5 * ndl + 0.5 if mapping == "half_lambert" else np.maximum(ndl, 0.0)
    w = len(table)
    return table[np.clip(np.floor(u * w).astype(int), 0, w - 1)]


def _light(value: object) -> tuple[float, float, float]:
    try:
        x, y, z = (float(c) for c in parse_light(value))
    except FormatError as exc:
        raise OptionError(exc.message, "light") from None
    return (x, y, z)


def write_matcap(
    ramp: Ramp,
    size: int = DEFAULT_SIZE,
    light: tuple[float, float, float] = (1.0, 0.0, 0.0),
    mapping: str = "clamped",
) -> bytes:
    levels = np.round(np.clip(sample(ramp).astype(np.float64), 0.0, 1.0) * 255).astype(np.uint8)
    rgba = matcap(levels, size, light, mapping)
    return _encode_png8(rgba, {"Software": "shade-table", "Title": ramp.name or "matcap"})


def matcap_cost(values: dict, width: int, ramps: int = 1) -> Cost:
    """The RGBA8 map, Pillow's copy of it and a worst-case PNG; a band's float64 arrays;
    about 64 operations a pixel (the normal, N·L and the index in float64, the PNG's zlib;
    measured: 4096², 1.1e9, takes 3 s)."""
    pixels = values["size"] ** 2
    return Cost(BASE_BYTES + 3 * 4 * pixels + 80 * _BAND * values["size"], 64 * pixels, "size")


FORMATS = {
    "matcap": Format(
        name="matcap",
        extension=".matcap.png",
        media_type="image/png",
        description="a sphere map (matcap) of the ramp for a view-space light: three.js "
        "MeshMatcapMaterial and Blender matcaps (uv = n.xy · 0.5 + 0.5)",
        write=write_matcap,
        lossy="a picture of the ramp on a sphere: the light is fixed in view space",
        options=specs(
            Option(
                "size",
                "int",
                "pixels a side",
                default=DEFAULT_SIZE,
                lo=MIN_SIZE,
                hi=MAX_SIZE,
                cost="bytes and work grow with size²",
            ),
            Option(
                "light",
                "string",
                "the view-space direction towards the light, x,y,z",
                default="1,0,0",
                check=_light,
            ),
            MAPPING,
        ),
        cost=matcap_cost,
    ),
}
