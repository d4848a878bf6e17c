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
from renderer.formats.base import Format, choice_option, int_option, parse_float
from renderer.formats.image import _encode_png8
from renderer.ramp.model import MAPPINGS, Ramp, sample

MIN_SIZE, MAX_SIZE, DEFAULT_SIZE = 16, 4096, 256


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


def normals(size: int) -> tuple[np.ndarray, np.ndarray]:
    """(size, size, 3) view-space unit normals at the pixel centres, top row first, and the
    mask of the pixels inside the disk."""
    c = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x, y = np.meshgrid(c, -c)
    rr = x * x + y * y
    inside = rr <= 1.0
    scale = np.where(inside, 1.0, 1.0 / np.sqrt(np.maximum(rr, 1e-12)))
    x, y = x * scale, y * scale
    z = np.sqrt(np.clip(1.0 - x * x - y * y, 0.0, None))
    return np.stack([x, y, z], -1), inside


def matcap(table: np.ndarray, size: int, light, mapping: str = "clamped") -> np.ndarray:
    """(size, size, 4) texels of ``table`` (W, 4): texel floor(u W) at each pixel's normal."""
    n, _ = normals(size)
    ndl = n @ np.asarray(light, dtype=np.float64)
    u = 0.5 * ndl + 0.5 if mapping == "half_lambert" else np.maximum(ndl, 0.0)
    w = len(table)
    return np.asarray(table)[np.clip(np.floor(u * w).astype(int), 0, w - 1)]


def write_matcap(
    ramp: Ramp, size: object = DEFAULT_SIZE, light: object = "1,0,0", mapping: object = "clamped"
) -> bytes:
    size = int_option({"size": size}, "size", DEFAULT_SIZE, MIN_SIZE, MAX_SIZE)
    mapping = choice_option({"mapping": mapping}, "mapping", "clamped", MAPPINGS)
    image = matcap(sample(ramp), size, parse_light(light), mapping)
    rgba = np.round(np.clip(image, 0.0, 1.0) * 255).astype(np.uint8)
    return _encode_png8(rgba, {"Software": "shade-table", "Title": ramp.name or "matcap"})


FORMATS = {
    "matcap": Format(
        name="matcap",
        extension=".matcap.png",
        media_type="image/png",
        description="a sphere map (matcap) of the ramp for a view-space light: three.js "
        "MeshMatcapMaterial and Blender matcaps (uv = n.xy · 0.5 + 0.5)",
        write=write_matcap,
        lossy="a picture of the ramp on a sphere: the light is fixed in view space",
        options={
            "size": f"pixels a side, {MIN_SIZE}..{MAX_SIZE} (default {DEFAULT_SIZE})",
            "light": "the view-space direction towards the light, x,y,z (default 1,0,0)",
            "mapping": "how N·L indexes the table: clamped max(N·L, 0) (default) or "
            "half_lambert 0.5·N·L + 0.5",
        },
    ),
}
