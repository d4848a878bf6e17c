"""Images out of rendered pixels, with PIL (and imagecodecs' zlib-ng for previews): encoding,
contact sheets, animations. No GL.

Images are (h, w, 4) uint8 sRGB RGBA arrays, as ``RenderResult.image`` holds them.
"""

import io
import struct
import zlib
from collections.abc import Sequence

import imagecodecs
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from renderer.errors import LimitError, UnsupportedFormatError

IMAGE_FORMATS = {"png": "image/png", "webp": "image/webp", "jpeg": "image/jpeg"}
ANIMATION_FORMATS = {"webp": "image/webp", "gif": "image/gif"}
_ALIASES = {"jpg": "jpeg"}
MAX_SHEET_PIXELS = 8192 * 8192

LABEL_HEIGHT = 20
GAP = 4
MAX_LABEL_COLUMN = 240  # the row labels' column, pixels at most


def image_format(
    name: object, allowed: dict[str, str] = IMAGE_FORMATS, field: str = "format"
) -> str:
    """Normalise an image format name ('jpg' -> 'jpeg'); UnsupportedFormatError otherwise."""
    key = _ALIASES.get(str(name).lower(), str(name).lower()) if isinstance(name, str) else None
    if key not in allowed:
        raise UnsupportedFormatError(
            f"image format must be one of {', '.join(allowed)}, got {name!r:.40}", field
        )
    return key


def _array(image: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(image, dtype=np.uint8)
    if a.ndim != 3 or a.shape[2] not in (3, 4):
        raise ValueError(f"expected (h, w, 3|4) uint8, got {a.shape}")
    return a


def _pil(image: np.ndarray) -> Image.Image:
    a = _array(image)
    return Image.fromarray(a, "RGBA" if a.shape[2] == 4 else "RGB")


def _flatten(img: Image.Image, background=(255, 255, 255)) -> Image.Image:
    """RGBA -> RGB over ``background`` (for JPEG, which has no alpha)."""
    if img.mode != "RGBA":
        return img.convert("RGB")
    base = Image.new("RGB", img.size, background)
    base.paste(img, mask=img.getchannel("A"))
    return base


def encode(image: np.ndarray, fmt: str = "png", quality: int = 92) -> bytes:
    """(h, w, 4) uint8 -> file bytes. WebP is lossless (band edges stay exact)."""
    fmt = image_format(fmt)
    if fmt == "png":
        return _png(_array(image))
    img = _pil(image)
    buf = io.BytesIO()
    if fmt == "webp":
        # Lossless at the fastest effort (method 0); exact keeps the colour under transparent
        # pixels.
        img.save(buf, "WEBP", lossless=True, quality=0, method=0, exact=True)
    else:
        _flatten(img).save(buf, "JPEG", quality=quality)
    return buf.getvalue()


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _png(a: np.ndarray) -> bytes:
    """A PNG of (h, w, 3|4) uint8, rows unfiltered, deflated by zlib-ng at level 1.

    A preview is flat bands, which deflate well unfiltered, and the editor waits for every
    one: 512² in 0.5 ms here, where libpng at zlib level 1 took 1.7-2.5 ms (and Pillow, which
    tries each filter on each row, 11), for files ~40% larger than libpng's (24 KiB). The
    container is three chunks (PNG 1.2, W3C: IHDR, IDAT, IEND), written here because no codec
    library here pairs PNG with zlib-ng; any PNG decoder reads it (tests: Pillow, libpng, and
    Chromium in the editor).
    """
    h, w, channels = a.shape
    buffer = bytearray(h * (1 + w * channels))  # zero: each row's filter type byte is None
    rows = np.frombuffer(buffer, dtype=np.uint8).reshape(h, -1)
    rows[:, 1:] = a.reshape(h, -1)
    color_type = 6 if channels == 4 else 2  # RGBA or RGB, 8 bits a channel
    header = struct.pack(">IIBBBBB", w, h, 8, color_type, 0, 0, 0)
    data = bytes(imagecodecs.zlibng_encode(buffer, level=1))
    return b"".join(
        [_PNG_SIGNATURE, _chunk(b"IHDR", header), _chunk(b"IDAT", data), _chunk(b"IEND", b"")]
    )


def _chunk(kind: bytes, data: bytes) -> bytes:
    crc = zlib.crc32(data, zlib.crc32(kind))
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def _font(size: int = 13):
    try:
        return ImageFont.load_default(size)
    except TypeError:  # Pillow without FreeType
        return ImageFont.load_default()


def _fit(draw: ImageDraw.ImageDraw, text: str, font, width: int) -> str:
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "…", font=font) > width:
        text = text[:-1]
    return text + "…"


def sheet_size(
    rows: int,
    cols: int,
    cell: tuple[int, int],
    row_labels: Sequence[str] | None = None,
    column_labels: Sequence[str] | None = None,
) -> tuple[int, int, int, int]:
    """A contact sheet's layout: (width, height, label column, label strip) in pixels. Known
    from the counts and the labels alone, so a request is checked against it before any cell
    is drawn."""
    w, h = cell
    left = 0
    if row_labels:
        font = _font()
        probe = ImageDraw.Draw(Image.new("RGBA", (1, 1)))
        left = min(
            max(int(probe.textlength(t, font=font)) for t in row_labels) + 2 * GAP,
            MAX_LABEL_COLUMN,
        )
    top = LABEL_HEIGHT if column_labels else 0
    return left + cols * w + (cols + 1) * GAP, top + rows * h + (rows + 1) * GAP, left, top


def contact_sheet(
    cells: Sequence[Sequence[np.ndarray]],
    row_labels: Sequence[str] | None = None,
    column_labels: Sequence[str] | None = None,
    background: tuple[int, int, int, int] = (255, 255, 255, 255),
    label_color: tuple[int, int, int, int] = (0, 0, 0, 255),
) -> np.ndarray:
    """A grid of equally sized images -> one (H, W, 4) uint8 image.

    ``cells[r][c]``: row r (a ramp in the article's Figure 6), column c (a view). Labels, when
    given, go in a left column (rows) and a top strip (columns).
    """
    if not cells or not cells[0]:
        raise ValueError("a contact sheet needs at least one cell")
    h, w = cells[0][0].shape[:2]
    rows, cols = len(cells), max(len(r) for r in cells)
    font = _font()
    width, height, left, top = sheet_size(rows, cols, (w, h), row_labels, column_labels)
    if width * height > MAX_SHEET_PIXELS:
        raise LimitError(f"the sheet would be {width}×{height} pixels, over the limit", "ramps")
    sheet = Image.new("RGBA", (width, height), tuple(background))
    draw = ImageDraw.Draw(sheet)
    for r, row in enumerate(cells):
        y = top + GAP + r * (h + GAP)
        for c, cell in enumerate(row):
            if cell.shape[:2] != (h, w):
                raise ValueError("contact sheet cells must share one size")
            x = left + GAP + c * (w + GAP)
            img = _pil(cell).convert("RGBA")
            sheet.alpha_composite(img, (x, y))
        if row_labels and r < len(row_labels):
            text = _fit(draw, row_labels[r], font, left - 2 * GAP)
            draw.text((GAP, y + h // 2), text, fill=tuple(label_color), font=font, anchor="lm")
    if column_labels:
        for c, label in enumerate(column_labels[:cols]):
            x = left + GAP + c * (w + GAP)
            text = _fit(draw, label, font, w)
            draw.text(
                (x + w // 2, top // 2 + 1), text, fill=tuple(label_color), font=font, anchor="mm"
            )
    return np.asarray(sheet, dtype=np.uint8).copy()


def animate(
    frames: Sequence[np.ndarray], fmt: str = "webp", fps: float = 12.0, loop: int = 0
) -> bytes:
    """Frames (each (h, w, 4) uint8) -> an animated WebP (lossless) or GIF."""
    fmt = image_format(fmt, ANIMATION_FORMATS)
    if not frames:
        raise ValueError("an animation needs at least one frame")
    duration = max(round(1000.0 / fps), 10)
    images = [_pil(f).convert("RGBA") for f in frames]
    buf = io.BytesIO()
    if fmt == "webp":
        images[0].save(
            buf,
            "WEBP",
            save_all=True,
            append_images=images[1:],
            duration=duration,
            loop=loop,
            lossless=True,
            quality=80,
            method=1,
        )
    else:
        # GIF has 1-bit transparency and a 256-colour palette: a toon render fits easily.
        pal = [_to_gif_frame(im) for im in images]
        pal[0].save(
            buf,
            "GIF",
            save_all=True,
            append_images=pal[1:],
            duration=duration,
            loop=loop,
            disposal=2,
            optimize=False,
        )
    return buf.getvalue()


def _to_gif_frame(img: Image.Image) -> Image.Image:
    alpha = np.asarray(img.getchannel("A"))
    # 255 colours, not 256: index 255 is kept free for transparency.
    q = img.convert("RGB").quantize(255, method=Image.Quantize.MEDIANCUT)
    if alpha.min() == 255:
        return q
    px = np.asarray(q).copy()
    px[alpha < 128] = 255
    out = Image.fromarray(px, "P")
    out.putpalette([*(q.getpalette() or [])[: 255 * 3], 0, 0, 0])
    out.info["transparency"] = 255
    return out
