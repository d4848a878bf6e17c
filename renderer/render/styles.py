"""What each render style asks of the GL pipeline: its composite shader variant, its uniforms,
its texture and the extra G-buffer channel (if any) its geometry pass writes.

The styles themselves are declared in ``renderer.render.params`` (``style``, a union on ``kind``);
the shading is in ``renderer/shaders/styles.glsl``. Every style reads the ramp texel at u: the
colour (cel, matcap), its luminance as an amount of ink (halftone, hatching) or its alpha as
the share of a shadow texture (textured).
"""

import base64
import binascii
import hashlib
import io
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from PIL import Image

from renderer.errors import LimitError
from renderer.formats import matcap as matcap_format
from renderer.ramp.color import linear_to_srgb, srgb_to_linear
from renderer.render import tam
from renderer.render.params import (
    MAX_PATTERN_IMAGE_BYTES,
    MAX_PATTERN_IMAGE_SIDE,
    ParamsError,
    linear_rgb,
)

#: the composite shader's STYLE define for each kind
CODES = {"cel": 0, "halftone": 1, "hatching": 2, "textured": 3, "matcap": 4}
#: what the geometry pass writes into the G-buffer's extra channel (``gbuffer.glsl`` g_aux)
AUX_NONE, AUX_UV, AUX_NORMAL = 0, 1, 2
#: the textured style's built-in shadow textures, by their index in styles.glsl
PATTERNS = ("hatch", "crosshatch", "dots", "paper")
#: styles.glsl's u_pattern for an image given as ``style.image``
IMAGE_PATTERN = len(PATTERNS)
#: the media types ``style.image`` may hold, with Pillow's name for each
IMAGE_TYPES = {"image/png": "PNG", "image/jpeg": "JPEG"}
_PNG_SIGNATURE, _PNG_END = b"\x89PNG\r\n\x1a\n", b"IEND\xaeB`\x82"
#: texels a side of the hatching style's tonal art map (one texel an output pixel on screen)
TAM_SIZE = 256
#: the halftone's spot-function threshold for each ink amount k / (N - 1)
THRESHOLDS = 33


def code(style) -> int:
    return CODES[style.kind]


def aux(style, has_uv: bool) -> int:
    """The extra G-buffer channel a style reads: texture coordinates for strokes that stick to
    the surface, the view-space normal for a matcap, or none."""
    if style.kind == "matcap":
        return AUX_NORMAL
    if getattr(style, "space", "screen") == "texture" and has_uv:
        return AUX_UV
    return AUX_NONE


def _rotation(degrees: float) -> tuple[float, float, float, float]:
    a = np.radians(degrees)
    c, s = float(np.cos(a)), float(np.sin(a))
    return (c, s, -s, c)  # column-major mat2: rotates screen coordinates by -angle


def _rgb(hex_color: str) -> tuple[float, float, float]:
    r, g, b = (float(c) for c in linear_rgb(hex_color))
    return (r, g, b)


def uniforms(style) -> dict[str, object]:
    """The composite uniforms of a style (sizes in output pixels; the shader scales by the
    supersampling factor itself)."""
    kind = style.kind
    if kind == "cel":
        return {}
    out: dict[str, object] = {}
    if hasattr(style, "ink"):
        out["u_ink"] = _rgb(style.ink)
    if hasattr(style, "paper"):
        out["u_paper"] = _rgb(style.paper)
    if hasattr(style, "angle"):
        out["u_rotation"] = _rotation(style.angle)
    if kind == "halftone":
        out["u_cell"] = float(style.cell)
        out["u_thresholds"] = tuple(float(t) for t in halftone_thresholds())
    if kind == "textured":
        out["u_pattern"] = IMAGE_PATTERN if style.image else PATTERNS.index(style.pattern)
        out["u_period"] = float(style.period)
    if kind == "hatching":
        out["u_tones"] = style.tones
        out["u_blend"] = int(style.blend)
        out["u_tam_size"] = float(TAM_SIZE)
        out["u_tam_scale"] = float(style.scale)
    return out


def tonal_art_map(style) -> tam.TonalArtMap:
    """The hatching style's map (generated once per set of options, then cached)."""
    return tam.generate(
        style.tones, TAM_SIZE, style.stroke_width, style.spacing, style.cross_from, style.seed
    )


def texture(params, table: np.ndarray) -> tuple[tuple, np.ndarray] | None:
    """(key, data) of the texture a render's style samples, or None: the tonal art map as
    (tones, size, size) ink for hatching; the sphere map of ``table`` (W, 4 sRGB) as
    (size, size, 4) linear texels, bottom row first (GL's v up), for matcap."""
    style = params.style
    if style.kind == "matcap":
        light = matcap_format.parse_light(params.light.direction)
        key: tuple = ("matcap", style.size, tuple(light), params.mapping, table.tobytes())
        image = matcap_format.matcap(table, style.size, light, params.mapping)
        lin = np.array(image, dtype=np.float32)
        lin[..., :3] = srgb_to_linear(np.clip(lin[..., :3], 0.0, 1.0))
        return key, lin[::-1]
    if style.kind == "hatching":
        key = ("tam", style.tones, style.stroke_width, style.spacing, style.cross_from, style.seed)
        return key, tonal_art_map(style).tones
    if style.kind == "textured" and style.image:
        own = pattern_image(style.image)
        return ("image", own.digest), own.ink
    return None


@dataclass(frozen=True)
class PatternImage:
    """The textured style's image as ink: (h, w) float32, 1 − its grey (the sRGB luminance
    an artist sees) × its alpha, bottom row first (GL's v up)."""

    digest: str  # sha-256 of the data URL: the uploaded texture's key
    ink: np.ndarray
    size: tuple[int, int]  # width, height


def _image_error(message: str) -> ParamsError:
    return ParamsError(message, "style.image")


@lru_cache(maxsize=4)
def pattern_image(data_url: str) -> PatternImage:
    """Decode a ``data:image/png;base64,...`` (or image/jpeg) URL, within the limits: the
    encoded size is checked from the URL's length before base64 decoding, the width and
    height from the image's header before its pixels are decoded. Cached by content (the
    URL), so validation and each render process decode one image once.

    Raises ``LimitError`` (413) over a limit, ``ParamsError`` (422) for anything else,
    each naming ``style.image``."""
    head, comma, payload = data_url.partition(",")
    parts = head.removeprefix("data:").split(";") if head.startswith("data:") else []
    media = parts[0].strip().lower() if parts else ""
    if not comma or not parts or parts[-1].strip().lower() != "base64":
        raise _image_error("must be a data URL: data:image/png;base64,... or image/jpeg")
    if media not in IMAGE_TYPES:
        raise _image_error(f"must be a PNG or JPEG image (image/png, image/jpeg), got {media!r}")
    payload = "".join(payload.split())
    encoded = len(payload) // 4 * 3 - payload[-2:].count("=")
    if encoded > MAX_PATTERN_IMAGE_BYTES:
        raise LimitError(
            f"the image file is {encoded} bytes, over the limit of {MAX_PATTERN_IMAGE_BYTES} "
            f"({MAX_PATTERN_IMAGE_BYTES // 1024 // 1024} MiB)",
            "style.image",
        )
    try:
        data = base64.b64decode(payload, validate=True)
    except (binascii.Error, ValueError):
        raise _image_error("the data URL's base64 is malformed") from None
    name = IMAGE_TYPES[media]
    if name == "PNG" and data.startswith(_PNG_SIGNATURE) and _PNG_END not in data[-4096:]:
        # Pillow decodes a PNG whose last chunk is cut short; the file is still truncated.
        raise _image_error("truncated PNG image: the IEND chunk is missing")
    try:
        image = Image.open(io.BytesIO(data), formats=[name])
    except Exception:  # Pillow says 'cannot identify image file' with several types
        raise _image_error(f"not a {name} image (its header cannot be read)") from None
    w, h = image.size
    if max(w, h) > MAX_PATTERN_IMAGE_SIDE:
        raise LimitError(
            f"the image is {w}×{h} pixels, over the limit of {MAX_PATTERN_IMAGE_SIDE}×"
            f"{MAX_PATTERN_IMAGE_SIDE}",
            "style.image",
        )
    try:
        rgba = np.asarray(image.convert("RGBA"), dtype=np.float32) / 255.0
    except Exception:  # truncated or damaged pixel data
        raise _image_error(f"damaged or truncated {name} image") from None
    luminance = srgb_to_linear(rgba[..., :3]) @ np.array([0.2126, 0.7152, 0.0722], np.float32)
    grey = linear_to_srgb(np.clip(luminance, 0.0, 1.0))
    ink = ((1.0 - grey) * rgba[..., 3]).astype(np.float32)
    digest = hashlib.sha256(data_url.encode()).hexdigest()
    return PatternImage(digest, np.ascontiguousarray(ink[::-1]), (w, h))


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
