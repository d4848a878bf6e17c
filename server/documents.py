"""Ramp documents and files as the HTTP layer handles them: parsing through the renderer (so
errors match the CLI), sampled tables, file names and URL endings."""

import re
import unicodedata
from urllib.parse import quote

from renderer import formats
from renderer.errors import UnsupportedFormatError
from renderer.formats.base import (
    file_stem,  # noqa: F401  (one file-name rule, re-exported)
    strip_controls,
)
from renderer.ramp.model import Ramp, sample
from server.errors import field_prefix


def parse_ramp(doc: object, prefix: str | None = None) -> Ramp:
    if prefix:
        with field_prefix(prefix):
            return Ramp.from_dict(doc)
    return Ramp.from_dict(doc)


def sampled(ramp: Ramp, mapping: str = "clamped", encoding: str = "srgb") -> dict:
    table = sample(ramp, None, mapping, encoding)
    return {
        "width": int(table.shape[0]),
        "encoding": encoding,
        "mapping": mapping,
        "texels": table.tolist(),
    }


def format_for_extension(ext: str, field: str = "format") -> str:
    """A URL ending (``texture.png``, ``texture.three.png``, ``texture.png16``) -> format name."""
    ext = ext.lower().lstrip(".")
    if ext in formats.FORMATS:
        return ext
    try:
        return formats.format_for_path(f"texture.{ext}")
    except UnsupportedFormatError as e:
        e.field = field
        raise


def media_type_of(fmt) -> str:
    """The Content-Type for a format; text formats say they are UTF-8."""
    text = fmt.media_type.startswith("text/") and "charset" not in fmt.media_type
    return f"{fmt.media_type}; charset=utf-8" if text else fmt.media_type


def content_disposition(filename: str, kind: str = "attachment") -> str:
    """RFC 6266: an ASCII ``filename`` for old clients and ``filename*`` for the real one,
    neither with a NUL, a control character or a bidirectional override in it."""
    filename = strip_controls(filename)
    ascii_name = unicodedata.normalize("NFKD", filename).encode("ascii", "ignore").decode()
    ascii_name = re.sub(r"[^A-Za-z0-9._-]+", "_", ascii_name).strip("_") or "download"
    header = f'{kind}; filename="{ascii_name}"'
    if ascii_name != filename:
        header += f"; filename*=UTF-8''{quote(filename, safe='')}"
    return header
