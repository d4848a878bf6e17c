"""The render request, declared once: every field's type, range, default and meaning.

These pydantic models are the only place a render is validated. The HTTP API takes them as its
request bodies (so ``/openapi.json`` shows every nested field typed), the CLI reads the same JSON
(``shade-table render --params``) and maps each of its flags onto a field, and the editor reads
the defaults from the server. Unknown keys are refused at every level, so a typo never silently
renders the default.

Colours are kept in their JSON form (canonical lower-case ``#rrggbb[aa]``, sRGB-encoded); the
renderer asks for linear values where it needs them. The shorthands people type (``"size": 512``,
``"antialias": 4``, ``"outline": false``, a line as ``true``/``false``, ``"specular": true``)
are normalised before validation, so the schema shows only the canonical form.
"""

from __future__ import annotations

import math
import types
import typing
from collections.abc import Mapping
from typing import Annotated, Any, Literal, TypeVar

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from renderer.errors import LimitError, ShadeTableError, UnsupportedFormatError
from renderer.ramp.color import format_hex, parse_hex, srgb_to_linear
from renderer.render import engines, wording
from renderer.render import pattern as patterns  # TexturedStyle has a field named pattern

MAX_SIZE = 4096
MAX_LINE_WIDTH = 64.0
#: a side of the supersampled frame; past this the G-buffer alone is gigabytes
MAX_SUPERSAMPLED_SIDE = 8192
DEFAULT_LIGHT = (0.5, 0.6, 0.62)
#: formats whose files come from CAD, where z is up (glTF, OBJ and the rest are y-up)
Z_UP_FORMATS = frozenset({"stl"})

Projection = Literal["perspective", "orthographic"]
UpAxis = Literal["auto", "y", "z"]
LightSpace = Literal["view", "world"]
Shading = Literal["pixel", "vertex"]
Mapping_ = Literal["clamped", "half_lambert"]
SilhouetteMethod = Literal["edges", "hull", "backface"]
Quality = Literal["full", "draft"]
#: a draft of an untextured mesh of more than DRAFT_ABOVE triangles draws a copy of about
#: DRAFT_TRIANGLES (renderer/mesh/draft.py), once the server has made it; below that a copy
#: would save too little to be worth a second GPU mesh. Above DRAFT_MAX none is made: the copy
#: of a 1M-triangle sphere took 10 s of a core (and 200 MB over the mesh's own arrays); at the
#: 5M upload limit it would be a minute or more of a core for one mesh.
DRAFT_ABOVE, DRAFT_TRIANGLES, DRAFT_MAX = 40_000, 30_000, 2_000_000


def _format_name(value: object) -> object:
    """'JPG' -> 'jpeg': file-extension spellings of the same encoding."""
    if isinstance(value, str):
        value = value.lower()
        return "jpeg" if value == "jpg" else value
    return value


ImageFormat = Annotated[Literal["png", "webp", "jpeg"], BeforeValidator(_format_name)]
AnimationFormat = Annotated[Literal["webp", "gif"], BeforeValidator(_format_name)]


class ParamsError(ShadeTableError):
    """A render parameter that is malformed or out of range; ``field`` names it."""

    code = "invalid_params"


# --- field types -----------------------------------------------------------------------------


def _canonical_hex(value: object) -> str:
    try:
        return format_hex(parse_hex(value))
    except ShadeTableError as e:
        raise _Breach(e.message, None) from None


# Strict: pydantic's lax mode would read true as 1 and "3" as 3; a render parameter is never
# either. (A strict float still takes a JSON integer.)
Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Whole = Annotated[int, Field(strict=True)]
HEX_PATTERN = "^#[0-9a-fA-F]{6}([0-9a-fA-F]{2})?$"
Hex = Annotated[
    str,
    BeforeValidator(_canonical_hex),
    Field(json_schema_extra={"pattern": HEX_PATTERN}, examples=["#000000"]),
]


# Angles and factors with their ranges, each declared once: the camera uses them, and so do a
# sheet's views (optional there; the bounds stay on the number, not the null, so the schema shows
# them as minimum and maximum).
Turn = Annotated[Number, Field(ge=-3600, le=3600)]  # degrees; ten turns either way
Elevation = Annotated[Number, Field(ge=-90, le=90)]  # degrees above the horizon
Zoom = Annotated[Number, Field(ge=0.05, le=50)]
Fov = Annotated[Number, Field(ge=1, le=150)]  # degrees


def linear_rgb(hex_color: str) -> np.ndarray:
    """``#rrggbb[aa]`` -> (3,) float32 linear RGB (alpha dropped)."""
    return srgb_to_linear(np.asarray(parse_hex(hex_color)[:3])).astype(np.float32)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=False)


class _Coloured:
    """A part with an sRGB ``color`` field, which each declares with its own default and
    meaning (declared only for the type checker here: a runtime annotation would make pydantic
    put the field first in every model and in the schema)."""

    if typing.TYPE_CHECKING:
        color: str

    def linear_color(self) -> np.ndarray:
        return linear_rgb(self.color)


def _switch(value: object) -> object:
    # An optional part: true turns it on with its defaults, false (or null) turns it off.
    if value is True:
        return {}
    if value is False:
        return None
    return value


OnOff = BeforeValidator(_switch)


# --- the parts of a render -------------------------------------------------------------------


class Camera(_Model):
    """An orbit camera framing the mesh's bounding sphere. Angles in degrees."""

    yaw: Turn = Field(
        30.0, description="turn about the up axis, degrees; positive turns the camera towards +x"
    )
    pitch: Elevation = Field(20.0, description="height above the horizon, degrees")
    zoom: Zoom = Field(1.0, description="lens zoom; 1 frames the whole mesh")
    fov: Fov = Field(35.0, description="vertical field of view, degrees (perspective only)")
    projection: Projection = Field("perspective", description="perspective or orthographic")
    up: UpAxis = Field(
        "auto",
        description="the mesh's up axis; auto is z for STL (CAD), y for glTF, OBJ and the rest",
    )

    def for_mesh(self, mesh_format: str) -> Camera:
        """This camera with ``up="auto"`` resolved for a mesh loaded from ``mesh_format``."""
        if self.up != "auto":
            return self
        up = "z" if mesh_format.lower() in Z_UP_FORMATS else "y"
        return self.model_copy(update={"up": up})


class Light(_Coloured, _Model):
    """A directional light. ``direction`` points from the surface towards the light."""

    direction: tuple[Number, Number, Number] = Field(
        DEFAULT_LIGHT, description="[x, y, z] towards the light, any length but zero"
    )
    azimuth: Turn | None = Field(
        None,
        exclude=True,
        description=(
            "instead of direction: degrees from the viewer (view space) or +z (world), "
            "positive towards +x"
        ),
    )
    elevation: Elevation | None = Field(
        None,
        exclude=True,
        description=("instead of direction: degrees above the horizontal, towards +y"),
    )
    color: Hex = Field("#ffffff", description="light colour, sRGB")
    space: LightSpace = Field(
        "view",
        description="view: fixed to the camera; world: fixed "
        "to the mesh, so orbiting moves the terminator",
    )

    @model_validator(mode="before")
    @classmethod
    def _angles_to_direction(cls, data: Any) -> Any:
        if not isinstance(data, Mapping) or ("azimuth" not in data and "elevation" not in data):
            return data
        if "direction" in data:
            raise _Breach("give either direction or azimuth/elevation, not both", "direction")
        data = dict(data)
        az, el = data.get("azimuth", 0.0), data.get("elevation", 0.0)
        if all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in (az, el)
        ):
            a, e = math.radians(az), math.radians(el)
            # Azimuth 0 points at the viewer (view) or along +z (world); positive azimuth
            # turns towards +x; elevation lifts towards +y.
            data["direction"] = (math.cos(e) * math.sin(a), math.sin(e), math.cos(e) * math.cos(a))
        return data

    @field_validator("direction")
    @classmethod
    def _not_zero(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if not all(math.isfinite(c) and abs(c) <= 1e6 for c in v):
            raise _Breach("each component must be a finite number within ±1e6", None)
        if math.hypot(*v) < 1e-9:
            raise _Breach("must not be the zero vector", None)
        return v


class Line(_Coloured, _Model):
    """One kind of outline. A width of 0 turns it off."""

    width: Number = Field(1.0, ge=0, le=MAX_LINE_WIDTH, description="output pixels")
    color: Hex = Field("#000000", description="sRGB")


class SilhouetteLine(Line):
    width: Number = Field(2.0, ge=0, le=MAX_LINE_WIDTH, description="output pixels")
    method: SilhouetteMethod = Field(
        "edges",
        description=(
            "edges: front/back face edges as quads; hull: an inflated back-face shell; "
            "backface: back faces drawn as wide lines"
        ),
    )


class CreaseLine(Line):
    angle: Number = Field(
        40.0, ge=0, le=180, description="draw edges whose faces meet at more than this many degrees"
    )


class Outline(_Model):
    """Lines drawn over the shaded mesh; each kind ``true``, ``false``/``null`` or an object."""

    silhouette: Annotated[SilhouetteLine | None, OnOff] = Field(
        SilhouetteLine(), description="the outline against the background and other parts"
    )
    crease: Annotated[CreaseLine | None, OnOff] = Field(
        CreaseLine(), description="edges sharper than angle"
    )
    material: Annotated[Line | None, OnOff] = Field(Line(), description="borders between materials")
    boundary: Annotated[Line | None, OnOff] = Field(
        None, description="open edges (holes, sheet borders)"
    )

    @field_validator("silhouette", "crease", "material", "boundary")
    @classmethod
    def _width_zero_is_off(cls, line: Line | None) -> Line | None:
        return None if line is not None and line.width == 0 else line


#: the kinds of line, in the order the G-buffer numbers them (shaders/flat.frag)
LINE_KINDS = tuple(Outline.model_fields)


class Antialias(_Model):
    """Edge smoothing: multisampling, and rendering larger then filtering down."""

    msaa: Literal[1, 2, 4, 8, 16] = Field(
        4, description="samples per pixel (capped to the driver's maximum)"
    )
    supersample: Literal[1, 2, 3, 4] = Field(
        1, description="render k× larger per side, then box-filter down"
    )


class Specular(_Coloured, _Model):
    """A hard highlight band: where N·H ≥ threshold the colour is added."""

    color: Hex = Field("#ffffff", description="sRGB")
    threshold: Number = Field(0.95, ge=0, le=1, description="N·H above which the band shows")


class Rim(_Coloured, _Model):
    """A hard rim band: where 1 − N·V ≥ 1 − width the colour is added."""

    color: Hex = Field("#ffffff", description="sRGB")
    width: Number = Field(
        0.25, ge=0, le=1, description="fraction of the N·V range, from the silhouette in"
    )
    lit_only: bool = Field(True, strict=True, description="only on the side facing the light")


# --- styles: the look each sample of the surface gets from the ramp -------------------------
# Every style keeps the outlines, the surface colour and both lookups (clamped, half-Lambert);
# each reads the ramp texel at u. renderer/render/styles.py turns them into composite uniforms.


class CelStyle(_Model):
    """Lander's look: the ramp's colour × surface × light, in hard bands."""

    kind: Literal["cel"] = "cel"


Angle = Annotated[
    Number, Field(ge=-360, le=360, description="degrees, counter-clockwise on screen")
]


class HalftoneStyle(_Model):
    """Screen-space dots, one per cell, whose area is the ramp's ink: 1 − the texel's grey
    (sRGB luminance), so dark bands get big dots. Lines, surface colour and the lookup stay."""

    kind: Literal["halftone"]
    cell: Number = Field(8.0, ge=2, le=256, description="dot spacing, output pixels")
    angle: Angle = Field(45.0)
    ink: Hex = Field("#000000", description="dot colour, sRGB (× the surface colour)")
    paper: Hex = Field(
        "#ffffff", description="colour between the dots, sRGB (× the surface colour)"
    )


class HatchingStyle(_Model):
    """Pen and ink from a tonal art map (renderer/render/tam.py): the ramp texel's ink (1 − its sRGB
    grey) picks one of ``tones`` nested hatch textures, blending the two either side; white
    is bare paper. Strokes lie in screen space, or in texture space on a mesh with UVs so
    they stay on the surface as it turns (a mesh without UVs is hatched in screen space)."""

    kind: Literal["hatching"]
    tones: Whole = Field(6, ge=2, le=9, description="hatch textures, light to dark")
    seed: Whole = Field(1, ge=0, le=2**31 - 1, description="the random strokes' seed")
    stroke_width: Number = Field(
        1.5, ge=0.5, le=16, description="pixels (texture space: map texels)"
    )
    spacing: Number = Field(
        4.0,
        ge=1,
        le=64,
        description="between the first strokes' centres (darker tones fill the rows "
        "between), pixels (texture space: map texels)",
    )
    angle: Angle = Field(45.0)
    cross_from: Annotated[Whole, Field(ge=1, le=9)] | None = Field(
        4, description="the tone (1 = lightest) from which strokes cross; null: never"
    )
    blend: bool = Field(
        True, strict=True, description="blend the two nearest tones; false: the nearest tone alone"
    )
    space: Literal["screen", "texture"] = Field(
        "screen", description="screen: strokes fixed to the image; texture: to the surface (UVs)"
    )
    scale: Number = Field(
        4.0, ge=0.01, le=1000, description="texture space: map repeats per UV unit"
    )
    ink: Hex = Field("#000000", description="stroke colour, sRGB (× the surface colour)")
    paper: Hex = Field("#ffffff", description="colour between strokes, sRGB (× the surface colour)")


#: the textured style's ``image``: at most this many pixels a side, and bytes of PNG/JPEG file
MAX_PATTERN_IMAGE_SIDE = patterns.MAX_SIDE
MAX_PATTERN_IMAGE_BYTES = patterns.MAX_BYTES


class TexturedStyle(_Model):
    """Lander's ToonTex: the ramp's alpha blends the surface colour with a shadow texture (a
    built-in pattern, or an image's darkness, in ink, screen space): alpha 1 is plain cel,
    alpha 0 the whole pattern, and between them a built-in pattern inks 1 − alpha of its
    area (thinner lines, smaller dots), so it keeps the tone. Two-column ``.shd`` tables
    (grey, alpha) render as he meant."""

    kind: Literal["textured"]
    pattern: Literal["hatch", "crosshatch", "dots", "paper"] = Field(
        "hatch", description="the built-in shadow texture (unless image is given)"
    )
    # A data URL keeps the request self-contained: no upload to store, expire or share
    # between servers, and a render, sheet or saved request replays from its JSON alone.
    image: str | None = Field(
        None,
        description="a shadow texture of your own, instead of pattern: a PNG or JPEG as a data "
        f"URL (data:image/png;base64,...), at most {MAX_PATTERN_IMAGE_SIDE}×"
        f"{MAX_PATTERN_IMAGE_SIDE} pixels and {MAX_PATTERN_IMAGE_BYTES // 1024 // 1024} MiB; its "
        "darkness (1 − the sRGB grey, × its alpha) is the ink, tiled period pixels wide",
        # Says what the string holds, so a client (the editor) offers a file picker for it.
        json_schema_extra={"format": "data-url", "contentMediaType": "image/png"},
    )
    period: Number = Field(
        6.0,
        ge=2,
        le=MAX_PATTERN_IMAGE_SIDE,
        description="pattern repeat, output pixels (an image: its width on screen; its own "
        "width in pixels shows it one to one)",
    )
    angle: Angle = Field(45.0)
    ink: Hex = Field("#000000", description="the pattern's colour, sRGB")
    # the image's file, checked from its header (renderer/render/pattern.py); its pixels are
    # decoded in the render process, never while a request is validated
    _file: patterns.PatternFile | None = PrivateAttr(None)

    @field_validator("image")
    @classmethod
    def _readable(cls, value: str | None) -> str | None:
        if value is not None:
            try:
                patterns.check(value)
            except ShadeTableError as e:
                error = LimitError if isinstance(e, LimitError) else ParamsError
                raise _Breach(e.message, None, error) from None
        return value

    def model_post_init(self, context: Any, /) -> None:
        self._file = None if self.image is None else patterns.check(self.image)

    def image_file(self) -> patterns.PatternFile | None:
        """``image``'s file, checked, still encoded."""
        return self._file


class MatcapStyle(_Model):
    """Shading through the ramp's sphere map (the ``matcap`` export) instead of the 1D table:
    the map is made for the render's light direction taken as view space, and looked up at
    the view-space normal (uv = n.xy · 0.5 + 0.5), so the light turns with the camera."""

    kind: Literal["matcap"]
    size: Annotated[Whole, Field(ge=16, le=4096)] = Field(
        512, description="the map's pixels a side"
    )


# --- target: the preview as an engine shows the exported file (renderer/render/targets.py) ---


class Target(_Model):
    """Render as ``engine`` shows this ramp's bundle (format=bundle&target=engine): its strip,
    its index (three.js and Unity half-Lambert, three.js the red channel only) and its texture
    import. The JSON response's ``target`` says how far that drifts from the canonical render.
    (``importer``, not ``import``: every field is also a CLI flag and a Python name.)"""

    engine: engines.PreviewEngine = Field(
        engines.DEFAULT_PREVIEW,
        description="the engine whose shading of the exported file to reproduce",
    )
    importer: Literal["as_bundled", "engine_default"] = Field(
        "as_bundled",
        description="as_bundled: the bundle's import settings (nearest, clamped, "
        "no mipmaps); engine_default: the engine's default import (bilinear, mipmaps, its "
        "default wrap)",
    )
    # The ramp drawn, for an engine that evaluates its stops rather than a strip (Blender's
    # ColorRamp): set by renderer/render/job.py, never read from a request.
    _ramp: Any = PrivateAttr(None)

    @property
    def ramp(self) -> Any:
        return self._ramp

    @model_validator(mode="after")
    def _importer_needs_an_import(self) -> Target:
        if self.importer != "as_bundled" and self.engine not in engines.IMPORT_NAMES:
            title = engines.ENGINES[self.engine].title
            raise _Breach(
                f"{title}'s material imports no texture (it evaluates the ramp's own stops): "
                "importer must be as_bundled",
                "importer",
            )
        return self


#: the render's look; the discriminator ``kind`` picks the style
Style = Annotated[
    CelStyle | HalftoneStyle | HatchingStyle | TexturedStyle | MatcapStyle,
    Field(discriminator="kind"),
]
STYLE_KINDS = frozenset(
    typing.get_args(m.model_fields["kind"].annotation)[0]
    for m in typing.get_args(typing.get_args(Style)[0])
)


def _style_shorthand(value: object) -> object:
    """``"halftone"`` -> ``{"kind": "halftone"}`` (what the CLI's ``--style`` gives)."""
    return {"kind": value} if isinstance(value, str) else value


def _size_shorthand(value: object) -> object:
    if isinstance(value, int) and not isinstance(value, bool):
        return [value, value]
    return value


def _antialias_shorthand(value: object) -> object:
    if value is None or value is False or value == "none":
        return {"msaa": 1, "supersample": 1}
    if isinstance(value, int) and not isinstance(value, bool):
        return {"msaa": value}
    return value


def _background(value: object) -> object:
    return None if value == "transparent" else value


Side = Annotated[Whole, Field(ge=1, le=MAX_SIZE)]
#: [width, height]; a number is a square
Size = Annotated[tuple[Side, Side], BeforeValidator(_size_shorthand)]


class RenderParams(_Model):
    """How to render: everything but which mesh and which ramp."""

    camera: Camera = Field(Camera(), description="the orbit camera")
    light: Light = Field(Light(), description="the directional light")
    outline: Annotated[
        Outline,
        BeforeValidator(lambda v: dict.fromkeys(LINE_KINDS) if v is None or v is False else v),
    ] = Field(
        Outline(),
        description="silhouette, crease, material and boundary lines; false turns all off",
    )
    size: Size = Field((512, 512), description="[width, height] in pixels (a number: square)")
    background: Annotated[Hex | None, BeforeValidator(_background)] = Field(
        "#ffffff", description='"#rrggbb", "#rrggbbaa", or "transparent" (null)'
    )
    shading: Shading = Field(
        "pixel",
        description="pixel: N·L per pixel; vertex: per vertex, "
        "then interpolated (Lander's original)",
    )
    mapping: Mapping_ = Field(
        "clamped",
        description="how N·L indexes the table: clamped max(N·L, 0), or half_lambert 0.5·N·L + 0.5",
    )
    base_color: Hex | None = Field(
        None,
        description="replace the surface colour of every "
        "material (sRGB); null keeps the mesh's own",
    )
    antialias: Annotated[Antialias, BeforeValidator(_antialias_shorthand)] = Field(
        Antialias(), description='edge smoothing; a number is MSAA samples, "none" turns it off'
    )
    soften: Number = Field(
        0.0,
        ge=0,
        le=16,
        description="band edges blurred over this many output pixels; 0 keeps them hard",
    )
    specular: Annotated[Specular | None, OnOff] = Field(
        None, description="a hard highlight band (true for the defaults)"
    )
    rim: Annotated[Rim | None, OnOff] = Field(
        None, description="a hard rim-light band (true for the defaults)"
    )
    resolution: Number = Field(
        1.0,
        ge=0.125,
        le=1.0,
        description="draw the image at this fraction of size, outlines, soften and style sizes "
        "scaled with it: the same picture at a lower resolution (the editor's frames during a "
        "drag: 0.5)",
    )
    quality: Quality = Field(
        "full",
        description="draft: for frames during a drag: no antialiasing, and an untextured mesh "
        f"of {DRAFT_ABOVE:,} to {DRAFT_MAX:,} triangles drawn from a simplified copy of "
        f"about {DRAFT_TRIANGLES:,} (once the server has made it, in the background after "
        "the mesh's first frame); full: as requested",
    )
    style: Annotated[Style, BeforeValidator(_style_shorthand)] = Field(
        CelStyle(),
        description='the look, each reading the ramp: {"kind": "cel"} (bands), '
        '"halftone", "hatching", "textured" or "matcap"; a string is the kind with its '
        "defaults",
    )
    target: Annotated[Target | None, OnOff] = Field(
        None,
        description="preview as an engine shows the exported bundle (true: three.js as "
        "bundled); null: the canonical render",
    )
    material_ramps: dict[Annotated[str, Field(min_length=1, max_length=200)], RampRef] | None = (
        Field(
            None,
            max_length=64,
            description="material name -> a ramp document, or a preset "
            "or saved-ramp id, for that material's surfaces (the others use ramp); the "
            "composite reads each material's row of a table atlas",
        )
    )

    @model_validator(mode="after")
    def _target_or_material_ramps(self) -> RenderParams:
        if self.target is not None and self.material_ramps:
            raise _Breach(
                "give target or material_ramps, not both: an engine preview of "
                "several ramps is not drawn yet",
                "material_ramps",
            )
        return self

    @model_validator(mode="after")
    def _supersampled_side(self) -> RenderParams:
        side = max(self.size) * self.antialias.supersample
        if side > MAX_SUPERSAMPLED_SIDE:
            raise _Breach(
                f"size × supersample must stay within {MAX_SUPERSAMPLED_SIDE} pixels "
                f"a side, got {max(self.size)} × {self.antialias.supersample}",
                "antialias.supersample",
                LimitError,
            )
        return self

    # What the GL side reads. Draft frames drop the samples, the costliest part on a CPU.
    @property
    def msaa(self) -> int:
        return 1 if self.quality == "draft" else self.antialias.msaa

    @property
    def supersample(self) -> int:
        return 1 if self.quality == "draft" else self.antialias.supersample

    @property
    def aspect(self) -> float:
        return self.size[0] / self.size[1]

    @property
    def drawn_size(self) -> tuple[int, int]:
        """The image's size: ``size`` × ``resolution``, at least a pixel a side."""
        r = self.resolution
        return (max(1, round(self.size[0] * r)), max(1, round(self.size[1] * r)))

    @property
    def pixel_scale(self) -> float:
        """Drawn pixels per output pixel of ``size``, supersamples counted: what line widths,
        soften and style sizes (all in output pixels) are multiplied by."""
        return self.supersample * self.resolution

    def geometry_key(self) -> str:
        """What the geometry passes read, as a key for their cached G-buffer: everything but
        the fields only the composite reads (so a new field is geometry unless listed there,
        which can only cost a redraw, never show a stale picture)."""
        return self.model_dump_json(exclude=COMPOSITE_ONLY)

    @classmethod
    def from_dict(cls, data: object) -> RenderParams:
        """Validate a JSON object; ``ParamsError``/``LimitError`` name the dotted field."""
        return validate(cls, {} if data is None else data)

    def to_dict(self) -> dict:
        """The canonical JSON form; ``from_dict`` of it gives these parameters back."""
        return self.model_dump(mode="json")

    def params(self) -> RenderParams:
        """The render parameters alone (a request body less its mesh, ramp and format)."""
        if type(self) is RenderParams:
            return self
        # The fields as they are: validated with the request (RenderParams' validators ran
        # on it, a subclass), so not dumped and checked again (a millisecond a request).
        names = RenderParams.model_fields.keys()
        return RenderParams.model_construct(
            self.model_fields_set & names, **{name: getattr(self, name) for name in names}
        )

    def with_camera(self, **changes: Any) -> RenderParams:
        """These parameters with camera fields changed, validated."""
        return self.model_validate(
            {**self.to_dict(), "camera": {**self.camera.model_dump(), **changes}}
        )


#: fields only the composite pass reads (renderer/shaders/composite.frag)
COMPOSITE_ONLY: dict[str, Any] = {
    "background": True,
    "soften": True,
    # The style's options are the composite's; what the geometry pass writes for a style (its
    # extra G-buffer channel) is added to the key by the pipeline (renderer/render/styles.py AUX).
    "style": True,
    # an engine's lookup replaces the table in the composite (renderer/render/targets.py)
    "target": True,
    # the G-buffer always holds the material index; which ramp each gets is the composite's
    "material_ramps": True,
    "light": {"color"},
    "specular": {"color"},
    "rim": {"color"},
    "outline": {kind: {"color"} for kind in LINE_KINDS},
}


class _Breach(ValueError):
    """Raised by a model validator to report a problem under one of the model's fields (and as
    a chosen error class), where pydantic would file it under the model as a whole."""

    def __init__(self, message: str, field: str | None, error: type[ShadeTableError] = ParamsError):
        super().__init__(message)
        self.message, self.field, self.error = message, field, error


# --- the request bodies ----------------------------------------------------------------------


class Stop(BaseModel):
    """One ramp stop."""

    model_config = ConfigDict(extra="forbid")
    position: float = Field(ge=0, le=1, description="u in [0, 1]")
    color: str = Field(
        description="#rrggbb or #rrggbbaa, sRGB", json_schema_extra={"pattern": HEX_PATTERN}
    )


class RampDocument(BaseModel):
    """A ramp document: stops, interpolation, colour space and table width.

    The fields are typed for readers and generated clients; the checking is
    ``Ramp.from_dict``'s, run over exactly what was sent, so the API, the importers and the CLI
    report a bad ramp in the same words (and as ``invalid_ramp``)."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "name": "Lander two-tone",
                    "stops": [
                        {"position": 0.0, "color": "#66667f"},
                        {"position": 0.375, "color": "#ffffff"},
                    ],
                    "interpolation": "constant",
                    "color_space": "srgb",
                    "width": 32,
                }
            ]
        },
    )
    version: Literal[1] = Field(1, description="document version; this build reads 1")
    name: str = Field("", max_length=200)
    stops: list[Stop] = Field(
        min_length=1, max_length=256, description="at most 256; unsorted is fine"
    )
    interpolation: Literal["constant", "linear", "smooth", "cubic"] = "constant"
    color_space: Literal["srgb", "linear", "oklab"] = Field(
        "srgb", description="where colours are mixed between stops"
    )
    width: int = Field(32, ge=2, le=4096, description="texels in the table")
    _ramp: Any = PrivateAttr(None)

    @model_validator(mode="wrap")
    @classmethod
    def _checked_as_a_ramp(cls, data: Any, handler: Any) -> Any:
        from renderer.ramp.model import Ramp

        if isinstance(data, cls):  # validated when it was made (server/jsonbody.py hands it on)
            return handler(data)
        # A subclass's own fields (how to sample, say) are not part of the document.
        own = set(cls.model_fields) - set(RampDocument.model_fields)
        doc = {k: v for k, v in data.items() if k not in own} if isinstance(data, dict) else data
        try:
            ramp = Ramp.from_dict(doc)
        except ShadeTableError as e:
            raise _Breach(e.message, e.field, type(e)) from None
        model = handler(data)
        model._ramp = ramp
        return model

    def to_ramp(self):
        """The validated ``renderer.ramp.model.Ramp``."""
        return self._ramp


RampRef = RampDocument | str
RenderParams.model_rebuild()  # material_ramps refers to RampRef, declared after it


class _Subject(_Model):
    mesh: str = Field(
        description="a built-in name (sphere, torus, ...) or an uploaded mesh id",
        min_length=1,
        max_length=200,
    )


class _OneRamp(_Model):
    ramp: RampRef | None = Field(
        None,
        description="a ramp document, or a preset or saved-ramp id; the default is lander-two-tone",
    )
    ramp_id: str | None = Field(None, description="a saved ramp's id, instead of ramp")

    @model_validator(mode="after")
    def _one_of(self):
        if self.ramp is not None and self.ramp_id is not None:
            raise _Breach("give ramp or ramp_id, not both", "ramp_id")
        return self


class RenderRequest(RenderParams, _Subject, _OneRamp):
    """``POST /api/render``: one image of one mesh with one ramp."""

    format: ImageFormat = Field("png", description="image encoding")


class View(_Model):
    """One column of a sheet: the camera fields that differ from the request's camera."""

    yaw: Turn | None = None
    pitch: Elevation | None = None
    zoom: Zoom | None = None
    fov: Fov | None = None
    projection: Projection | None = None
    up: UpAxis | None = None

    def label(self) -> str:
        parts = [
            f"{k} {v:g}" for k in ("yaw", "pitch", "zoom") if (v := getattr(self, k)) is not None
        ]
        return ", ".join(parts) or "default view"


class SheetRequest(RenderParams, _Subject):
    """``POST /api/render/sheet``: ramps (rows) × views (columns) in one labelled grid."""

    size: Size = Field((256, 256), description="one cell, [width, height] in pixels")
    ramps: list[RampRef] = Field(
        min_length=1, description="ramp documents, preset or saved-ramp ids (rows)"
    )
    views: list[View] | None = Field(
        None, min_length=1, description="cameras (columns); null: the request's camera alone"
    )
    labels: bool = Field(True, description="name the rows and columns")
    format: ImageFormat = Field("png", description="image encoding")

    def cell_params(self) -> list[RenderParams]:
        """One RenderParams per view (column)."""
        base = self.params()
        views = self.views or [View()]
        return [base.with_camera(**v.model_dump(exclude_none=True)) for v in views]


class TurntableRequest(RenderParams, _Subject, _OneRamp):
    """``POST /api/render/turntable``: one orbit from camera.yaw, as an animation."""

    size: Size = Field((256, 256), description="[width, height] in pixels")
    frames: Whole = Field(24, ge=1, le=360, description="frames in one orbit")
    fps: Number = Field(12.0, ge=1, le=60, description="frames a second")
    format: AnimationFormat = Field("webp", description="animation encoding")

    def frame_params(self) -> list[RenderParams]:
        base = self.params()
        yaw = base.camera.yaw
        return [
            base.model_copy(
                update={
                    "camera": base.camera.model_copy(update={"yaw": yaw + 360.0 * i / self.frames})
                }
            )
            for i in range(self.frames)
        ]


# --- walking the schema (for the CLI's flags and the editor's defaults) ---------------------


def unwrap(annotation: Any) -> tuple[Any, bool]:
    """``Annotated[X | None, ...]`` -> (X, optional)."""
    optional = False
    while True:
        origin = typing.get_origin(annotation)
        if origin is typing.Annotated:
            annotation = typing.get_args(annotation)[0]
        elif origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(annotation) if a is not type(None)]
            optional = optional or len(args) < len(typing.get_args(annotation))
            if len(args) != 1:
                return annotation, optional
            annotation = args[0]
        else:
            return annotation, optional


def is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def fields_of(model: type[BaseModel], prefix: str = ""):
    """(dotted path, FieldInfo, inner annotation, is an optional part) for every field, depth
    first: a sub-model's own entry (when it can be switched off), then its fields."""
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        inner, optional = unwrap(info.annotation)
        if is_model(inner):
            if optional:
                yield path, info, inner, True
            yield from fields_of(inner, f"{path}.")
        else:
            yield path, info, inner, False


def parts_on(model: type[BaseModel] = RenderParams) -> dict[str, dict]:
    """Every part that is off by default (``outline.boundary``, ``specular``, ``rim``), as it
    is when switched on: what a client shows before the user changes it."""
    return {
        path: inner().model_dump(mode="json")
        for path, info, inner, optional in fields_of(model)
        if optional and info.default is None
    }


# --- errors in words -------------------------------------------------------------------------


def field_path(loc: tuple[str | int, ...]) -> str | None:
    """('outline', 'silhouette', 'width') -> 'outline.silhouette.width'; ('stops', 3) ->
    'stops[3]'. pydantic's branch tags (``function-after[...]``, ``RampDocument``, ``str``)
    are not fields and are dropped."""
    parts = list(loc)
    if parts[:1] in (["body"], ["query"]):
        parts = parts[1:]
    out = ""
    for part in parts:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part and not _is_branch_tag(part):  # "": a dict key that is the problem
            out += f".{part}" if out else part
    return out or None


def _is_branch_tag(part: str) -> bool:
    return (
        "[" in part
        or part[:1].isupper()
        or part in ("str", "int", "float", "bool", "none")
        or part in STYLE_KINDS
    )  # a discriminated union's tag


def describe(error: Mapping) -> ShadeTableError:
    """One pydantic error (``ValidationError.errors()`` item) -> a ShadeTableError in words.

    The words are ``wording.WORDS``' (one row for each pydantic error type); here the error's
    class is chosen: a number or a count over its maximum is a LimitError (413), a limit, not
    a typo; an unknown image ``format`` an UnsupportedFormatError; a problem a validator of
    ours reported (``_Breach``) keeps its own words, class and field."""
    kind = error.get("type", "")
    loc = tuple(error.get("loc", ()))
    field = field_path(loc)
    ctx = error.get("ctx") or {}
    value = error.get("input")
    if kind in ("value_error", "assertion_error"):
        exc = ctx.get("error")
        if isinstance(exc, _Breach):
            inner = f"{field}.{exc.field}" if field and exc.field else (exc.field or field)
            return exc.error(exc.message, inner)
    message = wording.words(
        kind,
        ctx,
        got=_shown(value),
        count=len(value) if isinstance(value, (list, dict, str, tuple)) else "",
        name=str(loc[-1]) if loc else "",
    )
    if kind in ("too_long", "too_short") and ctx.get("field_type") == "Tuple":
        # a fixed shape ([width, height]), not a count with a cap
        n = ctx.get("max_length", ctx.get("min_length"))
        return ParamsError(f"must be a list of {n} items, got {_shown(value)}", field)
    if kind == "literal_error" and loc[-1:] == ("format",):
        return UnsupportedFormatError(message, field)
    limit = ctx.get("le", ctx.get("lt"))
    over_int = kind in ("less_than_equal", "less_than") and isinstance(limit, int)
    if (over_int and not isinstance(value, bool)) or kind in ("too_long", "string_too_long"):
        return LimitError(message, field)
    return ParamsError(message, field)


def _shown(value: object) -> str:
    text = repr(value)
    if isinstance(value, int) and not isinstance(value, bool) and len(text) > 12:
        return f"{text[:12]}… ({len(text)} digits)"
    return text if len(text) <= 40 else text[:39] + "…"


M = TypeVar("M", bound=BaseModel)


def validate(model: type[M], data: object) -> M:
    """``model.model_validate(data)`` with the first problem raised as a ShadeTableError."""
    try:
        return model.model_validate(data)
    except ValidationError as e:
        errors = e.errors(include_url=False)
        raise describe(errors[0]) from None
