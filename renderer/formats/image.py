"""Ramps as image strips: 8-bit ``png`` (read and write), 16-bit ``png16`` and the ``three``
gradient map for three.js ``MeshToonMaterial``.

Strips are W×1 by default, or W×H with identical rows (``height``), texel i in column i,
sRGB-encoded RGBA with an ``sRGB`` chunk saying so.
"""

import io
import struct
import zlib

import numpy as np
from PIL import Image, ImageFile, PngImagePlugin

from renderer.errors import RampError
from renderer.formats.base import (
    MAX_IMAGE_BYTES,
    MAX_IMAGE_HEIGHT,
    Format,
    FormatError,
    LimitError,
    as_format_error,
    grey,
    ramp_from_table,
    texels,
)
from renderer.formats.cost import BASE_BYTES, Cost
from renderer.formats.options import MAPPING, Option, specs
from renderer.ramp.model import MAX_WIDTH, MIN_WIDTH, Ramp, sample

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_STRIP_OPTIONS = specs(
    Option(
        "height",
        "int",
        "rows, all the same",
        default=1,
        lo=1,
        hi=MAX_IMAGE_HEIGHT,
        cost="bytes and work grow with width × height",
    ),
    MAPPING,
)
_SRGB_PERCEPTUAL = b"\x00"

THREE_LOADING_CODE = """\
// three.js (r152+): a MeshToonMaterial that shades like shade-table's render.
const texture = new THREE.TextureLoader().load('ramp.three.png');
texture.colorSpace = THREE.SRGBColorSpace;  // texels are sRGB: decode to linear, as we do
texture.minFilter = THREE.NearestFilter;    // hard band edges, no blending between texels
texture.magFilter = THREE.NearestFilter;
texture.generateMipmaps = false;
const material = new THREE.MeshToonMaterial({ color: 0xffffff, gradientMap: texture });
// three.js indexes the map with 0.5 * N.L + 0.5 (half-Lambert) and reads only the red
// channel; this PNG is resampled for that. For a one-to-one match with shade-table, light with
// one DirectionalLight of intensity Math.PI (three's physical units) and no ambient light.
"""


def _strip(table: np.ndarray, height: int, scale: int, dtype) -> np.ndarray:
    levels = np.round(np.clip(table.astype(np.float64), 0.0, 1.0) * scale).astype(dtype)
    return np.ascontiguousarray(np.broadcast_to(levels[None], (height, *levels.shape)))


def _encode_png8(rgba: np.ndarray, text: dict[str, str]) -> bytes:
    h, w = rgba.shape[:2]
    image = Image.frombytes("RGBA", (w, h), rgba.tobytes())
    info = PngImagePlugin.PngInfo()
    info.add(b"sRGB", _SRGB_PERCEPTUAL)
    for key, value in text.items():
        info.add_text(key, value)
    out = io.BytesIO()
    image.save(out, format="PNG", pnginfo=info, optimize=False)
    return out.getvalue()


def strip_cost(bytes_per_texel: int, copies: int):
    """A W×height strip: ``copies`` of its pixels held at once (png: the array, Pillow's
    image and the encoded file; png16: the compressed pieces and the file, as large as the
    pixels at worst)."""

    def cost(values: dict, width: int, ramps: int = 1) -> Cost:
        """A width × height strip: memory a few copies of its pixels, work about 6
        operations a byte of them (zlib at level 9 dominates)."""
        pixels = width * values["height"]
        work = 6 * bytes_per_texel * pixels
        return Cost(BASE_BYTES + copies * bytes_per_texel * pixels, work, "height")

    return cost


def write_png(ramp: Ramp, height: int = 1, mapping: str = "clamped") -> bytes:
    """(W, H) 8-bit sRGB RGBA strip of the ramp's table."""
    rgba = _strip(texels(ramp, mapping), height, 255, np.uint8)
    return _encode_png8(
        rgba,
        {"Software": "shade-table", "Title": ramp.name}
        if ramp.name
        else {"Software": "shade-table"},
    )


def write_png16(ramp: Ramp, height: int = 1, mapping: str = "clamped") -> bytes:
    """(W, H) 16-bit-per-channel sRGB RGBA strip (Pillow can't write 16-bit RGBA, so the PNG
    is assembled here: IHDR, sRGB, IDAT with filter 0 rows, IEND). The rows are all the same,
    so one is made and fed to the compressor ``height`` times: a 4096² strip held whole was
    128 MiB, and its joined copy as much again."""
    table = texels(ramp, mapping)
    row = b"\x00" + _strip(table, 1, 65535, ">u2").tobytes()
    w, h = len(table), height
    z = zlib.compressobj(9)
    idat = [piece for _ in range(h) if (piece := z.compress(row))]
    idat.append(z.flush())
    crc = zlib.crc32(b"IDAT")
    for piece in idat:
        crc = zlib.crc32(piece, crc)
    # the IDAT chunk's pieces go into the file as they are: one copy of the data, not three
    return b"".join(
        [
            _PNG_SIGNATURE,
            _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 6, 0, 0, 0)),
            _chunk(b"sRGB", _SRGB_PERCEPTUAL),
            _chunk(b"tEXt", b"Software\x00shade-table"),
            struct.pack(">I", sum(map(len, idat))) + b"IDAT",
            *idat,
            struct.pack(">I", crc & 0xFFFFFFFF),
            _chunk(b"IEND", b""),
        ]
    )


def _chunk(kind: bytes, payload: bytes) -> bytes:
    return (
        struct.pack(">I", len(payload))
        + kind
        + payload
        + struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF)
    )


def write_three(ramp: Ramp) -> bytes:
    """W×1 8-bit PNG for ``MeshToonMaterial.gradientMap``: the table resampled for
    half-Lambert indexing, grey in every channel (three.js reads red), opaque. The loading
    code (``THREE_LOADING_CODE``) rides along in a ``Comment`` text chunk."""
    table = sample(ramp, mapping="half_lambert")
    g = grey(table).astype(np.float64)
    rgba = np.stack([g, g, g, np.ones_like(g)], axis=1)
    return _encode_png8(
        _strip(rgba, 1, 255, np.uint8), {"Software": "shade-table", "Comment": THREE_LOADING_CODE}
    )


def read_png(data: bytes) -> Ramp:
    """An image strip -> ramp. The first row is the table (a W×H strip has equal rows). Runs of
    equal texels become a constant ramp; a smooth strip a linear ramp with stops at texel
    centres, only where a straight line doesn't already reproduce the texels. The ``Title``
    text chunk (which the writer sets to the ramp's name) names the ramp."""
    if not isinstance(data, bytes | bytearray | memoryview) or not bytes(data):
        raise FormatError("the PNG file is empty", "file")
    data = bytes(data)
    if len(data) > MAX_IMAGE_BYTES:
        raise LimitError(
            f"{len(data)} bytes is over the limit of {MAX_IMAGE_BYTES} for a PNG", "file"
        )
    if not data.startswith(_PNG_SIGNATURE):
        raise FormatError("not a PNG file (the signature is missing)", "file")
    if b"IEND\xaeB`\x82" not in data[-4096:]:
        # Pillow decodes a strip whose last chunk is cut short; the file is still truncated.
        raise FormatError("truncated PNG: the IEND chunk is missing", "file")
    try:
        png = Image.open(io.BytesIO(data), formats=["PNG"])
        w, h = png.size
        if w > MAX_WIDTH:
            raise LimitError(f"{w} texels wide is over the limit of {MAX_WIDTH}", "width")
        if h > MAX_IMAGE_HEIGHT:
            raise LimitError(f"{h} rows is over the limit of {MAX_IMAGE_HEIGHT}", "height")
        if w < MIN_WIDTH:
            raise FormatError(
                f"a ramp strip needs at least {MIN_WIDTH} texels across, got {w}", "width"
            )
        _load_first_row(png)
        title = png.text.get("Title", "") if hasattr(png, "text") else ""
        # png.size, not h: a non-interlaced strip is one row tall once its first row is loaded.
        strip: Image.Image = png if png.size[1] == 1 else png.crop((0, 0, w, 1))
        if strip.mode in ("I;16", "I;16B", "I;16L", "I"):
            row = np.asarray(strip, dtype=np.float64)[0] / 65535.0
            table = np.stack([row, row, row, np.ones_like(row)], axis=1)
            quantum = None
        else:
            row = np.asarray(strip.convert("RGBA"), dtype=np.float64)[0]
            table = row / 255.0
            quantum = 255.0
    except (FormatError, LimitError):
        raise
    except Exception as exc:  # Pillow reports damage with many types (OSError, SyntaxError...)
        raise FormatError(f"damaged or truncated PNG: {exc}", "file") from None
    if not np.all(np.isfinite(table)) or np.any((table < 0) | (table > 1)):
        raise FormatError("texel values out of range", "file")
    try:
        return ramp_from_table(table, quantum=quantum, name=" ".join(str(title).split())[:200])
    except RampError as exc:
        raise as_format_error(exc) from None


def _load_first_row(image: ImageFile.ImageFile) -> None:
    """Decode the strip's first row, the only one import reads, without the rest: a 65 KB
    4096² strip decoded whole (then converted and widened to float) cost 0.7 GB.

    A non-interlaced PNG is one zlib tile read top to bottom, so Pillow stops after the first
    row when told the image is one row tall (and skips the rest of the data). An interlaced
    one (rows in seven passes) is decoded whole, within the header's bounds (at most 4096²),
    for the caller to crop before converting.
    """
    w, h = image.size
    tile = image.tile
    if (
        len(tile) == 1
        and tile[0].codec_name == "zip"
        and not image.info.get("interlace")
        and tile[0].extents == (0, 0, w, h)
    ):
        image.tile = [tile[0]._replace(extents=(0, 0, w, 1))]
        image._size = (w, 1)
    image.load()


FORMATS = {
    "png": Format(
        name="png",
        extension=".png",
        media_type="image/png",
        description="W×1 (or W×height) 8-bit sRGB RGBA strip, texel i in column i",
        write=write_png,
        read=read_png,
        lossy="8 bits per channel; import recovers stops from runs (constant) or texel "
        "centres (linear)",
        options=_STRIP_OPTIONS,
        cost=strip_cost(4, 3),
    ),
    "png16": Format(
        name="png16",
        extension=".16.png",
        media_type="image/png",
        description="W×1 (or W×height) 16-bit-per-channel sRGB RGBA strip, for smooth ramps",
        write=write_png16,
        lossy="16 bits per channel",
        options=_STRIP_OPTIONS,
        cost=strip_cost(8, 2),
    ),
    "three": Format(
        name="three",
        extension=".three.png",
        media_type="image/png",
        description="three.js MeshToonMaterial.gradientMap: W×1 PNG resampled for half-Lambert "
        "(0.5·N·L + 0.5), shade in the red channel. Load it with "
        "texture.colorSpace = THREE.SRGBColorSpace, minFilter = magFilter = "
        "THREE.NearestFilter, generateMipmaps = false (code in the PNG's Comment)",
        write=write_three,
        lossy="three.js reads only the red channel: a coloured ramp becomes its luminance; 8 bits",
    ),
}
