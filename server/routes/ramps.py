"""Stateless ramp tools: sample, export to a file, import from a file, presets."""

from typing import Annotated, Literal

from fastapi import APIRouter, File, Query, Request, UploadFile
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response
from pydantic import BaseModel, ConfigDict, Field

from renderer import formats
from renderer.errors import FormatError, NotFoundError, UnsupportedFormatError
from renderer.formats import atlas
from renderer.formats.cost import check as check_cost
from renderer.ramp import presets
from renderer.ramp.model import Ramp
from server.deps import SettingsDep
from server.documents import content_disposition, file_stem, media_type_of, sampled
from server.exporting import runner
from server.jsonbody import JSONRoute
from server.schemas import RampDocument, SampledTable, SampleRequest
from server.settings import Settings

router = APIRouter(prefix="/api/ramps", tags=["ramps"], route_class=JSONRoute)
presets_router = APIRouter(prefix="/api/presets", tags=["ramps"])
formats_router = APIRouter(prefix="/api/formats", tags=["ramps"])


def export_options(request: Request, skip: tuple[str, ...] = ()) -> dict:
    """The writer options in the query string (``?encoding=linear&height=4``), every one of
    them: ``resolve`` refuses one the format doesn't take. ``skip``: the route's own
    parameters (``format``)."""
    return {k: v for k, v in request.query_params.items() if k not in skip}


def export_file(
    settings: Settings,
    ramps: list[Ramp],
    fmt: str,
    options: dict,
    filename: str | None = None,
    kind: str = "attachment",
) -> Response:
    """The one export path (files by POST, texture URLs, atlases): the options checked
    against the format's specs, its cost against this server's budget (413 naming the
    setting, before any work), then the file written in an export process under the
    deadline. Runs in a threadpool thread: it waits for the process."""
    format_ = formats.get(fmt)
    values = formats.resolve(format_.name, options)
    limits = settings.export_limits()
    width = max(r.width for r in ramps)
    check_cost(format_.name, formats.estimate(format_.name, values, width, len(ramps)), limits)
    data = runner(settings.export_workers).run(
        [r.to_dict() for r in ramps], format_.name, values, limits.export_timeout_s
    )
    name = filename or f"{file_stem(ramps[0].name)}{format_.file_extension(values)}"
    return Response(
        data,
        media_type=media_type_of(format_),
        headers={"Content-Disposition": content_disposition(name, kind)},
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
    settings: SettingsDep,
    format: Annotated[
        str,
        Query(
            description=f"{', '.join(formats.FORMATS)}; GET /api/formats lists them and "
            "their options (typed, with ranges and defaults), which go in the query string "
            "too: an option the format doesn't take is refused",
            examples=["png"],
        ),
    ] = "json",
) -> Response:
    return export_file(settings, [body.to_ramp()], format, export_options(request, ("format",)))


_ROW_HEIGHT, _PADDING = atlas.ATLAS_OPTIONS["row_height"], atlas.ATLAS_OPTIONS["padding"]


class AtlasRequest(BaseModel):
    """Several ramps for one atlas texture, and its layout (the atlas format's options)."""

    model_config = ConfigDict(extra="forbid")
    ramps: list[RampDocument] = Field(
        min_length=1,
        max_length=atlas.MAX_RAMPS,
        description="the ramps, one band each, top to bottom",
    )
    width: int | None = Field(
        None,
        ge=formats.options.WIDTH.lo,
        le=formats.options.WIDTH.hi,
        description="texels across; default: the widest ramp's width",
    )
    row_height: int = Field(
        int(_ROW_HEIGHT.default),  # type: ignore[call-overload]
        ge=_ROW_HEIGHT.lo,
        le=_ROW_HEIGHT.hi,
        description=_ROW_HEIGHT.description,
    )
    padding: int = Field(
        int(_PADDING.default),  # type: ignore[call-overload]
        ge=_PADDING.lo,
        le=_PADDING.hi,
        description=_PADDING.description,
    )
    mapping: Literal["clamped", "half_lambert"] = "clamped"


@router.post(
    "/atlas",
    summary="Several ramps in one texture: atlas.png, atlas.json (name → v), atlas.glsl",
    response_class=Response,
    responses={200: {"description": "a zip", "content": {"application/zip": {}}}},
)
def ramp_atlas(body: AtlasRequest, settings: SettingsDep) -> Response:
    options = body.model_dump(exclude={"ramps"}, exclude_none=True)
    ramps = [doc.to_ramp() for doc in body.ramps]
    return export_file(settings, ramps, "atlas", options, filename="atlas.zip")


@router.post("/import", summary=f"A ramp file ({', '.join(formats.readable())}) -> a ramp document")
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


@formats_router.get(
    "",
    summary="Ramp file formats, their writer options (typed: type, range or choices, "
    "default, what drives the cost) and what they lose",
)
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
