"""Ramp documents and files as the HTTP layer handles them: parsing through the renderer (so
errors match the CLI), sampled tables, file names and format look-ups."""

import mimetypes
import re
import unicodedata
from urllib.parse import quote

from renderer.errors import UnsupportedFormatError
from renderer.ramp import Ramp, sample
from server.errors import field_prefix

_MEDIA_FALLBACK = {
    "json": "application/json", "png": "image/png", "png16": "image/png",
    "bin": "application/octet-stream", "npy": "application/octet-stream",
    "shd": "text/plain; charset=utf-8", "ggr": "text/plain; charset=utf-8",
    "tres": "text/plain; charset=utf-8", "css": "text/css; charset=utf-8",
    "glsl": "text/plain; charset=utf-8", "hlsl": "text/plain; charset=utf-8",
    "h": "text/x-c; charset=utf-8", "three": "image/png",
}


def parse_ramp(doc: object, prefix: str | None = None) -> Ramp:
    if prefix:
        with field_prefix(prefix):
            return Ramp.from_dict(doc)
    return Ramp.from_dict(doc)


def sampled(ramp: Ramp, mapping: str = "clamped", encoding: str = "srgb") -> dict:
    table = sample(ramp, None, mapping, encoding)
    return {"width": int(table.shape[0]), "encoding": encoding, "mapping": mapping,
            "texels": table.tolist()}


def _formats():
    from renderer import formats

    return formats


def format_names() -> list[str]:
    try:
        return sorted(_formats().FORMATS)
    except (ImportError, AttributeError):  # a build without the formats package
        return []


def get_format(name: object, field: str = "format"):
    """The registered Format for a name, or UnsupportedFormatError (415) naming the field."""
    registry = _formats().FORMATS
    if not isinstance(name, str) or name.lower() not in registry:
        raise UnsupportedFormatError(
            f"unknown format {name!r:.40}; one of {', '.join(sorted(registry))}", field)
    return registry[name.lower()]


def extension_of(name: str) -> str:
    fmt = get_format(name)
    ext = getattr(fmt, "extension", None) or getattr(fmt, "ext", None) or name
    return str(ext).lstrip(".")


def media_type_of(name: str) -> str:
    fmt = get_format(name)
    mt = getattr(fmt, "media_type", None) or getattr(fmt, "mime", None)
    if mt:
        return mt if "charset" in mt or not mt.startswith("text/") else f"{mt}; charset=utf-8"
    if name in _MEDIA_FALLBACK:
        return _MEDIA_FALLBACK[name]
    guess = mimetypes.guess_type(f"x.{extension_of(name)}")[0]
    return guess or "application/octet-stream"


def is_readable(name: str) -> bool:
    fmt = get_format(name)
    for attr in ("read", "reader", "readable", "can_read"):
        if hasattr(fmt, attr):
            return bool(getattr(fmt, attr))
    return True


def format_for_extension(ext: str, field: str = "format") -> str:
    """A URL or file extension ('png', 'tres', 'three.png'...) -> registered format name."""
    formats = _formats()
    ext = ext.lower().lstrip(".")
    if ext in formats.FORMATS:
        return ext
    for name in formats.FORMATS:
        if extension_of(name).lower() == ext:
            return name
    try:
        return formats.format_for_path(f"file.{ext}")
    except UnsupportedFormatError as e:
        e.field = field
        raise


def file_stem(name: str, fallback: str = "ramp") -> str:
    """A file-name-safe stem from a ramp name: 'Lander two-tone' -> 'lander-two-tone'."""
    text = unicodedata.normalize("NFKC", name or "").strip()
    text = re.sub(r"[\\/:*?\"<>|\x00-\x1f\x7f]+", "", text)
    text = re.sub(r"\s+", "-", text).strip(".-").lower()
    return text[:100] or fallback


def content_disposition(filename: str, kind: str = "attachment") -> str:
    """RFC 6266: an ASCII ``filename`` for old clients and ``filename*`` for the real one."""
    ascii_name = unicodedata.normalize("NFKD", filename).encode("ascii", "ignore").decode()
    ascii_name = re.sub(r"[^A-Za-z0-9._-]+", "_", ascii_name).strip("_") or "download"
    header = f'{kind}; filename="{ascii_name}"'
    if ascii_name != filename:
        header += f"; filename*=UTF-8''{quote(filename, safe='')}"
    return header
