"""Colour encodings: hex strings, the sRGB transfer function and Oklab. Pure numpy.

Arrays are float in [0, 1] with channels last; alpha is never transformed.
"""

import re

import numpy as np

from renderer.errors import RampError

_HEX = re.compile(r"#([0-9a-fA-F]{6})([0-9a-fA-F]{2})?")


def parse_hex(text: object, field: str = "color") -> tuple[float, float, float, float]:
    """``#rrggbb`` or ``#rrggbbaa`` (sRGB-encoded) -> (r, g, b, a) floats in [0, 1]."""
    if not isinstance(text, str) or not _HEX.fullmatch(text):
        raise RampError(f"expected a colour like '#rrggbb' or '#rrggbbaa', got {text!r:.40}", field)
    digits = text[1:] + ("" if len(text) == 9 else "ff")
    r, g, b, a = (int(digits[i : i + 2], 16) / 255.0 for i in range(0, 8, 2))
    return (r, g, b, a)


def format_hex(rgba) -> str:
    """(r, g, b[, a]) floats -> ``#rrggbb``, or ``#rrggbbaa`` when alpha is not 1."""
    levels = [round(float(np.clip(c, 0.0, 1.0)) * 255) for c in rgba]
    if len(levels) == 4 and levels[3] == 255:
        levels = levels[:3]
    return "#" + "".join(f"{v:02x}" for v in levels)


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1 / 2.4) - 0.055)


# Björn Ottosson, "A perceptual color space for image processing" (2020).
_LMS_FROM_LINEAR = np.array(
    [
        [0.4122214708, 0.5363325363, 0.0514459929],
        [0.2119034982, 0.6806995451, 0.1073969566],
        [0.0883024619, 0.2817188376, 0.6299787005],
    ]
)
_OKLAB_FROM_LMS = np.array(
    [
        [0.2104542553, 0.7936177850, -0.0040720468],
        [1.9779984951, -2.4285922050, 0.4505937099],
        [0.0259040371, 0.7827717662, -0.8086757660],
    ]
)
_LMS_FROM_OKLAB = np.linalg.inv(_OKLAB_FROM_LMS)
_LINEAR_FROM_LMS = np.linalg.inv(_LMS_FROM_LINEAR)


def linear_to_oklab(rgb: np.ndarray) -> np.ndarray:
    lms = np.asarray(rgb, dtype=np.float64) @ _LMS_FROM_LINEAR.T
    return np.cbrt(lms) @ _OKLAB_FROM_LMS.T


def oklab_to_linear(lab: np.ndarray) -> np.ndarray:
    lms = (np.asarray(lab, dtype=np.float64) @ _LMS_FROM_OKLAB.T) ** 3
    return lms @ _LINEAR_FROM_LMS.T
