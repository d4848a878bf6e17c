"""The textured style's ``image``: a PNG or JPEG as a data URL, checked from its header.

``check(data_url) -> PatternFile`` is what validating a request does: the URL's form, the
file's size from the URL's length (before any base64 decoding), the base64 itself, and the
image's type, width and height from its header (PNG's IHDR chunk, JPEG's start-of-frame
marker) and, for a PNG, that its last chunk is there. No pixel is decoded and no image
library imported: a request is validated on the server's side, where decoding a 2 MiB image
for each of many requests would hold everything else up. The pixels are decoded in the
render process (renderer/render/styles.py ``pattern_image``), which reports damaged pixel
data naming ``style.image`` too.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import struct
from dataclasses import dataclass
from functools import lru_cache

from renderer.errors import LimitError, ShadeTableError

#: at most this many pixels a side, and bytes of PNG/JPEG file
MAX_SIDE = 1024
MAX_BYTES = 2 * 1024 * 1024
#: the media types ``style.image`` may hold, with the image type's name
TYPES = {"image/png": "PNG", "image/jpeg": "JPEG"}
_PNG_SIGNATURE, _PNG_END = b"\x89PNG\r\n\x1a\n", b"IEND\xaeB`\x82"
#: JPEG start-of-frame markers (SOF0..SOF15 less DHT, JPG and DAC), which give the size
_JPEG_SOF = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}
_FIELD = "style.image"


class PatternError(ShadeTableError):
    """A style image that is not a PNG or JPEG data URL, or is damaged (422)."""

    code = "invalid_params"


@dataclass(frozen=True)
class PatternFile:
    """The image file of a data URL, checked but not decoded."""

    kind: str  # "PNG" or "JPEG"
    data: bytes  # the file
    size: tuple[int, int]  # width, height, from the header
    digest: str  # sha-256 of the data URL: the uploaded texture's key


def _error(message: str) -> PatternError:
    return PatternError(message, _FIELD)


def _png_size(data: bytes) -> tuple[int, int] | None:
    if not data.startswith(_PNG_SIGNATURE) or data[12:16] != b"IHDR" or len(data) < 24:
        return None
    w, h = struct.unpack(">II", data[16:24])
    return w, h


def _jpeg_size(data: bytes) -> tuple[int, int] | None:
    """The frame's size from the first start-of-frame marker, walking the segments."""
    if not data.startswith(b"\xff\xd8"):
        return None
    i, n = 2, len(data)
    while i + 4 <= n:
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        if marker in (0x01, *range(0xD0, 0xD8)):  # standalone markers: no length
            i += 2
            continue
        if marker in (0xD9, 0xDA):  # end of image, or the scan began without a frame
            return None
        (length,) = struct.unpack(">H", data[i + 2 : i + 4])
        if marker in _JPEG_SOF:
            if i + 9 > n:
                return None
            h, w = struct.unpack(">HH", data[i + 5 : i + 9])
            return w, h
        i += 2 + length
    return None


@lru_cache(maxsize=8)
def check(data_url: str) -> PatternFile:
    """The file a ``data:image/png;base64,...`` (or image/jpeg) URL holds, within the limits.

    Raises ``LimitError`` (413) over a limit, ``PatternError`` (422) for anything else, each
    naming ``style.image``. Cached by the URL: a sheet's cells and a turntable's frames share
    one check."""
    head, comma, payload = data_url.partition(",")
    parts = head.removeprefix("data:").split(";") if head.startswith("data:") else []
    media = parts[0].strip().lower() if parts else ""
    if not comma or not parts or parts[-1].strip().lower() != "base64":
        raise _error("must be a data URL: data:image/png;base64,... or image/jpeg")
    if media not in TYPES:
        raise _error(f"must be a PNG or JPEG image (image/png, image/jpeg), got {media!r}")
    payload = "".join(payload.split())
    encoded = len(payload) // 4 * 3 - payload[-2:].count("=")
    if encoded > MAX_BYTES:
        raise LimitError(
            f"the image file is {encoded} bytes, over the limit of {MAX_BYTES} "
            f"({MAX_BYTES // 1024 // 1024} MiB)",
            _FIELD,
        )
    try:
        data = base64.b64decode(payload, validate=True)
    except (binascii.Error, ValueError):
        raise _error("the data URL's base64 is malformed") from None
    kind = TYPES[media]
    if kind == "PNG" and data.startswith(_PNG_SIGNATURE) and _PNG_END not in data[-4096:]:
        # A PNG whose last chunk is cut short: decoders read what is there; it is truncated.
        raise _error("truncated PNG image: the IEND chunk is missing")
    size = _png_size(data) if kind == "PNG" else _jpeg_size(data)
    if size is None or min(size) < 1:
        raise _error(f"not a {kind} image (its header cannot be read)")
    w, h = size
    if max(w, h) > MAX_SIDE:
        raise LimitError(
            f"the image is {w}×{h} pixels, over the limit of {MAX_SIDE}×{MAX_SIDE}", _FIELD
        )
    return PatternFile(kind, data, size, hashlib.sha256(data_url.encode()).hexdigest())
