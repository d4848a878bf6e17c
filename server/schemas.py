"""Pydantic models of the HTTP API: structure and OpenAPI examples only.

Semantics (positions in [0, 1], hex colours, widths, camera ranges...) are checked by the
renderer (``Ramp.from_dict``, ``RenderParams.from_dict``) so the API and the CLI report the
same problem in the same words; that is why nested parameters are typed loosely here.
"""

from typing import Any

from pydantic import BaseModel, ConfigDict, Field

TWO_TONE = {
    "name": "Lander two-tone",
    "stops": [{"position": 0.0, "color": "#66667f"}, {"position": 0.375, "color": "#ffffff"}],
    "interpolation": "constant",
    "color_space": "srgb",
    "width": 32,
}

RENDER_EXAMPLE = {
    "mesh": "torus",
    "ramp": {"stops": [{"position": 0, "color": "#404060"},
                       {"position": 0.375, "color": "#ffffff"}],
             "interpolation": "constant", "width": 32},
    "size": [512, 512],
    "format": "png",
    "background": "#ffffff",
    "shading": "pixel",
    "mapping": "clamped",
    "light": {"direction": [0.5, 0.6, 0.62], "color": "#ffffff", "space": "view"},
    "camera": {"yaw": 30, "pitch": 20, "zoom": 1.0, "fov": 35, "projection": "perspective",
               "up": "y"},
    "outline": {"silhouette": {"width": 2, "color": "#000000"},
                "crease": {"width": 1, "color": "#000000", "angle": 40},
                "material": {"width": 1, "color": "#000000"}},
    "base_color": None,
}

_ENUM = "json_schema_extra"


class StopModel(BaseModel):
    model_config = ConfigDict(extra="allow")
    position: Any = Field(description="u in [0, 1]", json_schema_extra={"type": "number"})
    color: Any = Field(description="#rrggbb or #rrggbbaa, sRGB",
                       json_schema_extra={"type": "string"})


class RampDocument(BaseModel):
    """A ramp document (DESIGN.md §2). Unknown keys are refused by the renderer."""

    model_config = ConfigDict(extra="allow", json_schema_extra={"examples": [TWO_TONE]})
    version: Any = Field(1, json_schema_extra={"type": "integer"})
    name: Any = Field("", json_schema_extra={"type": "string"})
    stops: list[StopModel] = Field(description="at most 256; unsorted is fine")
    interpolation: Any = Field("constant", json_schema_extra={
        "type": "string", "enum": ["constant", "linear", "smooth", "cubic"]})
    color_space: Any = Field("srgb", json_schema_extra={
        "type": "string", "enum": ["srgb", "linear", "oklab"]})
    width: Any = Field(32, description="texels, 2..4096",
                       json_schema_extra={"type": "integer"})

    def raw(self) -> dict:
        return self.model_dump(exclude_unset=True)


class SampleRequest(RampDocument):
    """A ramp document plus how to sample it."""

    model_config = ConfigDict(extra="allow", json_schema_extra={"examples": [TWO_TONE]})
    mapping: Any = Field("clamped", json_schema_extra={
        "type": "string", "enum": ["clamped", "half_lambert"]})
    encoding: Any = Field("srgb", json_schema_extra={
        "type": "string", "enum": ["srgb", "linear"]})


class SampledTable(BaseModel):
    width: int
    encoding: str
    mapping: str = "clamped"
    texels: list[list[float]] = Field(description="(W, 4) RGBA floats in [0, 1]")


class SavedRampOut(BaseModel):
    id: str
    name: str
    version: int
    created_at: str
    updated_at: str
    ramp: dict = Field(description="the ramp document")
    url: str
    texture_url: str = Field(description="GET this with any format extension")


class CreatedRamp(SavedRampOut):
    edit_token: str = Field(description="returned only here: PUT and DELETE need it in "
                            "X-Edit-Token")


class RampPage(BaseModel):
    items: list[SavedRampOut]
    total: int
    limit: int
    offset: int


class MeshOut(BaseModel):
    id: str
    name: str
    format: str
    builtin: bool = False
    triangles: int
    vertices: int
    bounds: Any
    materials: Any
    warnings: list[str] = []
    size_bytes: int | None = None
    description: str | None = None


class MeshList(BaseModel):
    items: list[MeshOut]


class RenderRequest(BaseModel):
    """Every field but ``mesh`` is optional; see DESIGN.md §5 for the defaults."""

    model_config = ConfigDict(extra="allow", json_schema_extra={"examples": [RENDER_EXAMPLE]})
    mesh: str = Field(description="a built-in name (sphere, torus, ...) or an uploaded mesh id")
    ramp: RampDocument | str | None = Field(
        None, description="a ramp document, or a preset id or saved-ramp id")
    ramp_id: str | None = Field(None, description="a saved ramp's id, instead of ramp")
    format: Any = Field("png", json_schema_extra={"type": "string",
                                                  "enum": ["png", "webp", "jpeg"]})
    size: Any = Field(None, json_schema_extra={"type": "array", "items": {"type": "integer"},
                                               "example": [512, 512]})
    background: Any = Field(None, description='"#rrggbb", "#rrggbbaa" or "transparent"')
    shading: Any = Field(None, json_schema_extra={"enum": ["pixel", "vertex"]})
    mapping: Any = Field(None, json_schema_extra={"enum": ["clamped", "half_lambert"]})
    light: Any = Field(None, description="direction [x,y,z] or azimuth/elevation, color, space")
    camera: Any = Field(None, description="yaw, pitch, zoom, fov, projection, up")
    outline: Any = Field(None, description="silhouette, crease, material, boundary lines; "
                         "false turns all off")
    base_color: Any = None
    antialias: Any = Field(None, description='MSAA samples, "none" or {msaa, supersample}')
    soften: Any = None
    specular: Any = None
    rim: Any = None


SHEET_EXAMPLE = {
    "mesh": "torus",
    "ramps": [TWO_TONE, {"stops": [{"position": 0, "color": "#202040"},
                                   {"position": 0.5, "color": "#8080c0"},
                                   {"position": 0.9, "color": "#ffffff"}]}],
    "views": [{"yaw": 0, "pitch": 10}, {"yaw": 90, "pitch": 30}],
    "size": [256, 256],
    "labels": True,
}


class SheetRequest(BaseModel):
    model_config = ConfigDict(extra="allow", json_schema_extra={"examples": [SHEET_EXAMPLE]})
    mesh: str
    ramps: list[Any] = Field(description="ramp documents or saved-ramp ids (rows)")
    views: list[Any] | None = Field(None, description="cameras (columns)")
    format: Any = Field("png", json_schema_extra={"enum": ["png", "webp", "jpeg"]})
    labels: bool = True
    size: Any = Field(None, description="one cell, [w, h]")


TURNTABLE_EXAMPLE = {"mesh": "knot", "ramp": TWO_TONE, "frames": 24, "size": [256, 256],
                     "format": "webp", "fps": 12}


class TurntableRequest(BaseModel):
    model_config = ConfigDict(extra="allow", json_schema_extra={"examples": [TURNTABLE_EXAMPLE]})
    mesh: str
    ramp: RampDocument | str | None = None
    ramp_id: str | None = None
    frames: Any = Field(24, json_schema_extra={"type": "integer"})
    fps: Any = Field(12, json_schema_extra={"type": "number"})
    format: Any = Field("webp", json_schema_extra={"enum": ["webp", "gif"]})
    size: Any = None


class ErrorDetail(BaseModel):
    code: str
    message: str
    field: str | None = None


class ErrorBody(BaseModel):
    error: ErrorDetail
