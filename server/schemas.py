"""The HTTP API's own response models and OpenAPI examples.

The request bodies of renders (and the ramp document) are declared once, in
``renderer.render.params``, where the CLI reads them too; this module adds what only HTTP has.
"""

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from renderer.render.params import RampDocument

TWO_TONE: dict[str, Any] = {
    "name": "Lander two-tone",
    "stops": [{"position": 0.0, "color": "#66667f"}, {"position": 0.375, "color": "#ffffff"}],
    "interpolation": "constant",
    "color_space": "srgb",
    "width": 32,
}

RENDER_EXAMPLE = {
    "mesh": "torus",
    "ramp": {
        "stops": [{"position": 0, "color": "#404060"}, {"position": 0.375, "color": "#ffffff"}],
        "interpolation": "constant",
        "width": 32,
    },
    "size": [512, 512],
    "format": "png",
    "background": "#ffffff",
    "shading": "pixel",
    "mapping": "clamped",
    "light": {"direction": [0.5, 0.6, 0.62], "color": "#ffffff", "space": "view"},
    "camera": {
        "yaw": 30,
        "pitch": 20,
        "zoom": 1.0,
        "fov": 35,
        "projection": "perspective",
        "up": "y",
    },
    "outline": {
        "silhouette": {"width": 2, "color": "#000000"},
        "crease": {"width": 1, "color": "#000000", "angle": 40},
        "material": {"width": 1, "color": "#000000"},
    },
    "base_color": None,
}


class SampleRequest(RampDocument):
    """A ramp document plus how to sample it."""

    model_config = ConfigDict(extra="allow", json_schema_extra={"examples": [TWO_TONE]})
    mapping: Literal["clamped", "half_lambert"] = Field(
        "clamped", description="clamped max(N·L, 0), or half_lambert 0.5·N·L + 0.5"
    )
    encoding: Literal["srgb", "linear"] = "srgb"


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
    edit_token: str = Field(
        description="returned only here: PUT and DELETE need it in X-Edit-Token"
    )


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


SHEET_EXAMPLE = {
    "mesh": "torus",
    "ramps": [
        TWO_TONE,
        {
            "stops": [
                {"position": 0, "color": "#202040"},
                {"position": 0.5, "color": "#8080c0"},
                {"position": 0.9, "color": "#ffffff"},
            ]
        },
    ],
    "views": [{"yaw": 0, "pitch": 10}, {"yaw": 90, "pitch": 30}],
    "size": [256, 256],
    "labels": True,
}


TURNTABLE_EXAMPLE = {
    "mesh": "knot",
    "ramp": TWO_TONE,
    "frames": 24,
    "size": [256, 256],
    "format": "webp",
    "fps": 12,
}


class ErrorDetail(BaseModel):
    code: str
    message: str
    field: str | None = None


class ErrorBody(BaseModel):
    error: ErrorDetail
