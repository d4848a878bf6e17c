"""The engines a ramp is exported for, declared once: one ``Engine`` entry each, read by the
render request's ``target.engine`` (renderer/render/params.py), the ``bundle`` format's
``target`` option and writers (renderer/formats/bundle.py, one writer per entry) and the
engine previews (renderer/render/targets.py).

An entry says what an engine does with the exported file: its bundle, how it indexes and
stores the strip (``Preview``; None: shade-table cannot preview it; ``color_ramp``: no strip,
the engine evaluates the exported stops, as Blender's ColorRamp node), what its importer does
by default (``Import``) and where each of those facts comes
from (``citations``; docs/FORMATS.md gives them in full). Plain data, no imports beyond the
standard library: validating a request reads it.

Adding an engine: its entry here, its writer in renderer/formats/bundle.py ``WRITERS``, and
(when it has a ``preview``) nothing else: the schema, the bundle's option and the preview
read the entry. (A ``color_ramp`` preview also needs its model of the engine's evaluation,
as renderer/render/colorband.py is Blender's.)
"""

from __future__ import annotations

import typing
from dataclasses import dataclass

#: how an importer filters: magnification, minification within a mip level and between levels
#: (None: no mipmaps), wrap
Filter = typing.Literal["nearest", "linear"]


@dataclass(frozen=True)
class Import:
    """A texture import: magnification filter, mipmaps (filter within a level, filter between
    levels; None: no mipmaps), wrap."""

    mag: Filter
    mipmaps: tuple[Filter, Filter] | None
    wrap: typing.Literal["clamp", "repeat"]


#: what every bundle's import settings say: nearest, no mipmaps, clamped
AS_BUNDLED = Import("nearest", None, "clamp")


@dataclass(frozen=True)
class Preview:
    """How the engine shades with its strip, as the render's ``target`` reproduces it: the
    strip is the canonical table resampled for half-Lambert indexing (``half_lambert``), at
    least ``min_width`` texels, its grey in every channel (``red_only``: the engine reads
    red), stored in 8 bits (``eight_bit``) or as floats. ``color_ramp``: no strip at all, the
    engine evaluates the exported ramp's own stops (Blender's ColorRamp node, modelled in
    renderer/render/colorband.py); the preview then needs the ramp, not only its table, and
    there is no texture import (``default_import`` None)."""

    half_lambert: bool
    min_width: int = 1
    red_only: bool = False
    eight_bit: bool = True
    color_ramp: bool = False


@dataclass(frozen=True)
class Engine:
    name: str  # the API's and the CLI's name
    title: str  # as people write it
    bundle: str  # what the bundle holds (docs, /api/formats)
    preview: Preview | None
    #: the engine's default texture import (``importer: engine_default``); None: no preview
    default_import: Import | None
    citations: tuple[str, ...]


#: Unity toon shaders' sample ramps are 256×4: the bundle's strip is at least that wide
UNITY_MIN_WIDTH = 256

# Default imports: GL's are the spec's initial texture state (with glGenerateMipmap); three's
# the Texture constructor's; Unity's the TextureImporter's Bilinear (no blend between mip
# levels); Godot's a sampler with no hint (the project's linear-mipmap default, repeat).
ENGINES: dict[str, Engine] = {
    e.name: e
    for e in (
        Engine(
            "godot",
            "Godot",
            "godot png + tres",
            Preview(half_lambert=False),
            Import("linear", ("linear", "linear"), "repeat"),
            ("https://docs.godotengine.org/en/stable/classes/class_resourceimportertexture.html",),
        ),
        Engine(
            "unity",
            "Unity",
            "unity 8-bit half-Lambert png",
            Preview(half_lambert=True, min_width=UNITY_MIN_WIDTH),
            Import("linear", ("linear", "nearest"), "repeat"),
            (
                "https://docs.unity3d.com/ScriptReference/TextureImporter.html",
                "https://docs.unity3d.com/ScriptReference/FilterMode.html",
                "https://docs.unity3d.com/ScriptReference/TextureWrapMode.html",
            ),
        ),
        Engine(
            "three",
            "three.js",
            "three red-channel png",
            Preview(half_lambert=True, red_only=True),
            Import("linear", ("linear", "linear"), "clamp"),
            ("https://threejs.org/docs/#api/en/materials/MeshToonMaterial",),
        ),
        Engine(
            "blender",
            "Blender",
            "blender ColorRamp",
            Preview(half_lambert=False, color_ramp=True),
            None,
            (
                "https://docs.blender.org/manual/en/latest/render/shader_nodes/converter/color_ramp.html",
                "https://docs.blender.org/manual/en/latest/render/shader_nodes/shader/diffuse.html",
                "https://docs.blender.org/manual/en/latest/render/color_management.html",
            ),
        ),
        Engine(
            "gl",
            "OpenGL",
            "gl float32",
            Preview(half_lambert=False, eight_bit=False),
            Import("linear", ("nearest", "linear"), "repeat"),
            ("https://registry.khronos.org/OpenGL-Refpages/gl4/html/glTexImage1D.xhtml",),
        ),
    )
}
#: the render's default ``target.engine``
DEFAULT_PREVIEW = "three"
#: the engines whose preview has a texture import to choose (``target.importer``)
IMPORT_NAMES = tuple(n for n, e in ENGINES.items() if e.default_import is not None)
#: the engines a render can preview: the default first (the schema lists it so), then the rest
PREVIEW_NAMES = (
    DEFAULT_PREVIEW,
    *(n for n, e in ENGINES.items() if e.preview is not None and n != DEFAULT_PREVIEW),
)
BUNDLE_NAMES = tuple(ENGINES)

if typing.TYPE_CHECKING:
    PreviewEngine = str
else:
    #: ``target.engine``'s type: a Literal of PREVIEW_NAMES (an enum in the schema)
    PreviewEngine = typing.Literal[PREVIEW_NAMES]


#: the render process's memory a preview takes beyond the render itself, per drawn pixel: the
#: canonical frame read back, both frames as int16, their difference and edge maps and two
#: Euclidean distance transforms (float64 distances, int32 feature indices) for the drift
#: figure (renderer/render/targets.py drift). Measured at 4096² (unity, engine_default, a
#: 4096-wide ramp, MSAA 1, peak RSS of the render): +1,901 MiB against +915 MiB for the same
#: render without a target, 62 bytes a pixel. The lookup itself is at most 14 rows of 4,096
#: texels (a few MB), whatever the engine and importer.
PREVIEW_BYTES_PER_PIXEL = 64
PREVIEW_LOOKUP_BYTES = 14 * 4096 * 4 * 8 * 4


def preview_bytes(pixels: int) -> int:
    """What previewing a render of ``pixels`` drawn pixels adds to the render process."""
    return pixels * PREVIEW_BYTES_PER_PIXEL + PREVIEW_LOOKUP_BYTES


def preview(name: str) -> tuple[Engine, Preview, Import | None]:
    """An engine that previews, with its preview model and default import (None: the engine
    imports no texture, ``Preview.color_ramp``)."""
    engine = ENGINES[name]
    if engine.preview is None:
        raise ValueError(f"{engine.title} has no preview")
    return engine, engine.preview, engine.default_import
