"""Ramp file formats: one module per family, each ending in a ``FORMATS`` dict, collected here.

    write(ramp, "ggr") -> bytes           write(ramp, "png", height=8, width=64)
    read(data, "shd") -> Ramp             format_for_path("toon.tres") -> "tres"
    read(data, filename="oneshad.shd")    -> Ramp named "oneshad" (format from the ending)

Every writer takes ``width`` (resample the ramp to that many texels first) and the options its
``Format.options`` declares (``options.Option`` specs); values may be strings, as from a query
string. ``resolve`` checks them (the one place options are checked) and ``estimate`` says what the
export will take, before any work. Readers turn damaged input into ``FormatError`` naming the
line or field, and input over a limit into ``LimitError``.
"""

from dataclasses import replace
from pathlib import PurePath, PureWindowsPath

from renderer.errors import UnsupportedFormatError
from renderer.formats import (
    atlas,
    blender,
    bundle,
    code,
    document,
    ggr,
    godot,
    image,
    matcap,
    raw,
    shd,
    tam,
)
from renderer.formats import options as _options
from renderer.formats.base import Format
from renderer.formats.cost import Cost
from renderer.ramp.model import Ramp

__all__ = [
    "FORMATS",
    "Format",
    "estimate",
    "export",
    "format_for_path",
    "name_from_path",
    "names",
    "read",
    "readable",
    "resolve",
    "write",
]

FORMATS: dict[str, Format] = {
    **document.FORMATS,
    **image.FORMATS,
    **raw.FORMATS,
    **shd.FORMATS,
    **ggr.FORMATS,
    **godot.FORMATS,
    **code.FORMATS,
    **matcap.FORMATS,
    **blender.FORMATS,
    **bundle.FORMATS,
    **atlas.FORMATS,
    **tam.FORMATS,
}

# File name endings, longest first wins: "toon.three.png" is a three.js map, "toon.png" a strip.
# Each format's own endings, and a few other names files go by.
_ALIASES = {".png16.png": "png16", ".raw": "bin"}
_SUFFIXES = {
    **{ext: name for name, fmt in FORMATS.items() for ext in fmt.extensions()},
    **_ALIASES,
}
_ENDINGS = sorted(_SUFFIXES, key=len, reverse=True)


def names() -> list[str]:
    return list(FORMATS)


def readable() -> list[str]:
    """The formats with a reader (the ⇄ ones)."""
    return [name for name, fmt in FORMATS.items() if fmt.read is not None]


def get(name: object) -> Format:
    if not isinstance(name, str) or name.lower() not in FORMATS:
        raise UnsupportedFormatError(
            f"unknown format {name!r:.40}; choose one of {', '.join(FORMATS)}", "format"
        )
    return FORMATS[name.lower()]


def resolve(name: str, options: dict) -> dict:
    """The options sent for format ``name`` (strings or JSON values) checked against its
    specs: every option typed, defaults filled in (``width`` is ``None`` for the ramp's own).
    An unknown option or a bad value is an ``OptionError`` naming it."""
    fmt = get(name)
    return _options.resolve(fmt.name, fmt.options, options)


def estimate(name: str, values: dict, width: int, ramps: int = 1) -> Cost:
    """What writing ``ramps`` ramps of ``width`` texels in format ``name`` with resolved
    ``values`` takes (``cost.Cost``), from the request alone."""
    return get(name).cost(values, values.get("width") or width, ramps)


def write(ramp: Ramp, name: str, **options) -> bytes:
    """The ramp as a file in format ``name``; ``options`` as sent (checked by ``resolve``)."""
    return write_resolved(ramp, name, resolve(name, options))


def write_resolved(ramp: Ramp, name: str, values: dict) -> bytes:
    """The ramp as a file in format ``name`` for options ``resolve`` gave."""
    values = dict(values)
    width = values.pop("width", None)
    if width is not None:
        ramp = ramp.with_width(width)
    return get(name).write(ramp, **values)


def export(docs: list[dict], name: str, values: dict) -> bytes:
    """What an export job does where it runs (the server's export process): ramp documents
    in format ``name`` with resolved ``values``; several ramps only for ``atlas``, whose
    ``width`` is the atlas's."""
    ramps = [Ramp.from_dict(doc) for doc in docs]
    if name == "atlas":
        return atlas.zip_atlas(atlas.build(ramps, **values))
    (ramp,) = ramps
    return write_resolved(ramp, name, values)


def read(data: bytes, name: str | None = None, *, filename: object = None) -> Ramp:
    """A file in format ``name`` -> Ramp. Formats without a reader -> UnsupportedFormatError.

    ``filename`` (the file's name or path, e.g. an upload's): the format when ``name`` is not
    given, and the ramp's name when the file carries none (``.shd``, an untitled PNG...):
    its stem without the format's ending, ``oneshad.shd`` -> ``"oneshad"``.
    """
    if name is None:
        if filename is None:
            raise UnsupportedFormatError("give the format or a file name to tell it from", "format")
        name = format_for_path(filename)
    fmt = get(name)
    if fmt.read is None:
        raise UnsupportedFormatError(
            f"format {fmt.name} can be written but not read; readable formats: "
            f"{', '.join(readable())}",
            "format",
        )
    ramp = fmt.read(data)
    if not ramp.name and filename is not None:
        stem = name_from_path(filename)
        if stem:
            ramp = replace(ramp, name=stem)
    return ramp


def name_from_path(path: object) -> str:
    """A ramp name from a file name: the last path part (``/`` or ``\\``, as browsers may send
    Windows paths) without its format ending (``toon.three.png`` -> ``toon``), at most 200
    characters; ``""`` when nothing is left."""
    base = PureWindowsPath(str(path)).name  # splits on both separators
    lower = base.lower()
    for suffix in _ENDINGS:
        if lower.endswith(suffix):
            base = base[: -len(suffix)]
            break
    else:
        base = PurePath(base).stem if "." in base.lstrip(".") else base
    return " ".join(base.split())[:200]


def format_for_path(path) -> str:
    """The format a file name's ending implies (``.ggr`` -> ``ggr``)."""
    lower = PurePath(str(path)).name.lower()
    for suffix in _ENDINGS:
        if lower.endswith(suffix) and len(lower) > len(suffix) - 1:
            return _SUFFIXES[suffix]
    ending = PurePath(lower).suffix or lower
    raise UnsupportedFormatError(
        f"no format for files ending {ending!r}; known endings: {', '.join(_SUFFIXES)}", "format"
    )
