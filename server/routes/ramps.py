"""Stateless ramp tools: sample, export to a file, import from a file, presets."""

from typing import Annotated, Literal

from fastapi import APIRouter, File, Query, Request, UploadFile
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response
from pydantic import BaseModel, ConfigDict, Field

from renderer import formats
from renderer.errors import FormatError, NotFoundError, UnsupportedFormatError
from renderer.formats import atlas
from renderer.ramp import presets
from server.documents import content_disposition, file_stem, media_type_of, sampled
from server.jsonbody import JSONRoute
from server.schemas import RampDocument, SampledTable, SampleRequest

router = APIRouter(prefix="/api/ramps", tags=["ramps"], route_class=JSONRoute)
presets_router = APIRouter(prefix="/api/presets", tags=["ramps"])
formats_router = APIRouter(prefix="/api/formats", tags=["ramps"])


def export_options(request: Request, fmt: str) -> dict:
    """The format's writer options from the query string (``?encoding=linear&height=4``);
    the writer parses and checks them (errors name the option)."""
    accepted = {"width", *formats.get(fmt).options}
    return {k: v for k, v in request.query_params.items() if k in accepted}


def ramp_file(ramp, fmt: str, options: dict, kind: str = "attachment") -> Response:
    data = formats.write(ramp, fmt, **options)
    format_ = formats.get(fmt)
    filename = f"{file_stem(ramp.name)}{format_.file_extension(options)}"
    return Response(
        data,
        media_type=media_type_of(format_),
        headers={"Content-Disposition": content_disposition(filename, kind)},
    )


@router.post("/sample", summary="Sample a ramp to its shade table", response_model=SampledTable)
def sample_ramp(body: SampleRequest) -> dict:
    return sampled(body.to_ramp(), body.mapping, body.encoding)


@router.post(
    "/export",
    summary="A ramp as a file in any format",
    response_class=Response,
    responses={
        200: {
            "description": "the file, as an attachment",
            "content": {"application/octet-stream": {}},
        }
    },
)
def export_ramp(
    body: RampDocument,
    request: Request,
    format: Annotated[
        str,
        Query(
            description="json, png, png16, bin, npy, shd, ggr, tres, css, "
            "glsl, hlsl, h, three, matcap, blender, bundle (with "
            "target=godot|unity|three|blender|gl), tam (the hatching style's tonal "
            "art map); GET /api/formats lists "
            "them and their options, which go in the query string too",
            examples=["png"],
        ),
    ] = "json",
) -> Response:
    return ramp_file(body.to_ramp(), format, export_options(request, format))


class AtlasRequest(BaseModel):
    """Several ramps for one atlas texture, and its layout."""

    model_config = ConfigDict(extra="forbid")
    ramps: list[RampDocument] = Field(
        min_length=1,
        max_length=atlas.MAX_RAMPS,
        description="the ramps, one band each, top to bottom",
    )
    width: int | None = Field(
        None, ge=2, le=4096, description="texels across; default: the widest ramp's width"
    )
    row_height: int = Field(1, ge=1, le=atlas.MAX_ROW_HEIGHT, description="rows per ramp")
    padding: int = Field(
        1,
        ge=0,
        le=atlas.MAX_PADDING,
        description="copies of each ramp's row above and below it, so "
        "bilinear reads never mix two ramps",
    )
    mapping: Literal["clamped", "half_lambert"] = "clamped"


@router.post(
    "/atlas",
    summary="Several ramps in one texture: atlas.png, atlas.json (name → v), atlas.glsl",
    response_class=Response,
    responses={200: {"description": "a zip", "content": {"application/zip": {}}}},
)
def ramp_atlas(body: AtlasRequest) -> Response:
    data = atlas.write_atlas(
        [doc.to_ramp() for doc in body.ramps],
        width=body.width,
        row_height=body.row_height,
        padding=body.padding,
        mapping=body.mapping,
    )
    return Response(
        data,
        media_type="application/zip",
        headers={"Content-Disposition": content_disposition("atlas.zip")},
    )


@router.post("/import", summary="A ramp file (json, png, shd, ggr, tres) -> a ramp document")
async def import_ramp(
    file: Annotated[UploadFile, File(description="the ramp file")],
    format: Annotated[str | None, Query(description="default: from the file's extension")] = None,
) -> dict:
    filename = file.filename or None
    if format is None and filename is None:
        raise UnsupportedFormatError(
            "can't tell the format without a file name; pass ?format=", "format"
        )
    data = await file.read()
    if not data:
        raise FormatError("the uploaded file is empty", "file")
    ramp = await run_in_threadpool(formats.read, data, format, filename=filename)
    return ramp.to_dict()


@formats_router.get("", summary="Ramp file formats, their writer options and what they lose")
def list_formats() -> dict:
    return {"formats": [f.describe() for _, f in sorted(formats.FORMATS.items())]}


@presets_router.get("", summary="Built-in ramps")
def list_presets() -> dict:
    return {
        "presets": [
            {"id": key, "name": ramp.name or key, "ramp": ramp.to_dict()}
            for key, ramp in presets.PRESETS.items()
        ]
    }


@presets_router.get("/{preset_id}", summary="One built-in ramp as a ramp document")
def get_preset(preset_id: str) -> dict:
    ramp = presets.PRESETS.get(preset_id)
    if ramp is None:
        raise NotFoundError(f"no preset named {preset_id[:64]!r}", "preset_id")
    return ramp.to_dict()
