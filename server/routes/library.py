"""The saved-ramp library (docs/DESIGN.md §5).

Ids are unguessable; the ``edit_token`` comes back once, on create, and PUT/DELETE need it in
``X-Edit-Token``. Every response carries the ramp's ``version`` (also as the ETag); sending it
back in ``If-Match`` makes a PUT conditional (409 if someone saved in between). Without
If-Match the PUT replaces the document atomically (last write wins, nothing is half-written).
"""

import re
from typing import Annotated

from fastapi import APIRouter, Path, Query, Request, status
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response

from renderer.formats.base import CONTROL_CHARS
from renderer.render.params import ParamsError
from server.deps import EditToken, IfMatch, RampStoreDep, SettingsDep, WriteAccess
from server.documents import format_for_extension, parse_ramp
from server.errors import HttpError
from server.jsonbody import JSONRoute
from server.routes.ramps import export_file, export_options
from server.schemas import CreatedRamp, RampDocument, RampPage, SavedRampOut
from server.storage import SavedRamp

router = APIRouter(prefix="/api/ramps", tags=["library"], route_class=JSONRoute)

RampId = Annotated[str, Path(description="the id returned on create", max_length=64)]


def _out(request: Request, saved: SavedRamp) -> dict:
    base = str(request.base_url).rstrip("/")
    return {
        "id": saved.id,
        "name": saved.name,
        "version": saved.version,
        "created_at": saved.created_at.isoformat(),
        "updated_at": saved.updated_at.isoformat(),
        "ramp": saved.doc,
        "url": f"{base}/api/ramps/{saved.id}",
        "texture_url": f"{base}/api/ramps/{saved.id}/texture.png",
    }


def _etag(saved: SavedRamp) -> dict[str, str]:
    return {"ETag": f'"{saved.version}"'}


_VERSION = re.compile(r"[0-9]{1,18}")  # a version fits the database's 64-bit integer


def _version(if_match: str | None) -> int | None:
    if if_match is None or if_match.strip() == "*":
        return None
    text = if_match.strip().removeprefix("W/").strip('"')
    if not _VERSION.fullmatch(text):  # not str.isdigit(): "²" is a digit int() refuses
        raise HttpError(400, 'If-Match must be a version, e.g. "3"', "If-Match")
    return int(text)


@router.post(
    "",
    status_code=status.HTTP_201_CREATED,
    response_model=CreatedRamp,
    dependencies=[WriteAccess],
    summary="Save a ramp; returns its edit_token once",
)
def create_ramp(
    body: RampDocument, store: RampStoreDep, request: Request, response: Response
) -> dict:
    doc = body.to_ramp().to_dict()
    saved, token = store.create(doc)
    out = _out(request, saved)
    response.headers["Location"] = out["url"]
    response.headers.update(_etag(saved))
    return {**out, "edit_token": token}


@router.get("", response_model=RampPage, summary="Saved ramps, newest first")
def list_ramps(
    store: RampStoreDep,
    request: Request,
    q: Annotated[str | None, Query(max_length=200, description="part of the name")] = None,
    limit: Annotated[int, Query(ge=1, le=200)] = 50,
    offset: Annotated[int, Query(ge=0, le=10_000_000)] = 0,
) -> dict:
    if q is not None and CONTROL_CHARS.search(q):
        # SQLite's LIKE stops at a NUL: "%\x00%" matched every ramp
        raise ParamsError(
            "must not hold control characters (NUL, ...) or bidirectional formatting "
            "(U+200E/F, U+202A–U+202E, U+2066–U+2069)",
            "q",
        )
    items, total = store.list(q, limit, offset)
    return {
        "items": [_out(request, s) for s in items],
        "total": total,
        "limit": limit,
        "offset": offset,
    }


@router.get("/{ramp_id}", response_model=SavedRampOut, summary="One saved ramp")
def get_ramp(ramp_id: RampId, store: RampStoreDep, request: Request, response: Response) -> dict:
    saved = store.get(ramp_id)
    response.headers.update(_etag(saved))
    return _out(request, saved)


@router.put(
    "/{ramp_id}",
    response_model=SavedRampOut,
    dependencies=[WriteAccess],
    summary="Replace a saved ramp (needs X-Edit-Token)",
)
def update_ramp(
    ramp_id: RampId,
    body: RampDocument,
    store: RampStoreDep,
    request: Request,
    response: Response,
    token: EditToken = None,
    if_match: IfMatch = None,
) -> dict:
    doc = body.to_ramp().to_dict()
    saved = store.update(ramp_id, token, doc, _version(if_match))
    response.headers.update(_etag(saved))
    return _out(request, saved)


@router.delete(
    "/{ramp_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    dependencies=[WriteAccess],
    summary="Delete a saved ramp (needs X-Edit-Token)",
)
def delete_ramp(ramp_id: RampId, store: RampStoreDep, token: EditToken = None) -> Response:
    store.delete(ramp_id, token)
    return Response(status_code=204)


@router.get(
    "/{ramp_id}/texture.{ext}",
    response_class=Response,
    summary="A saved ramp as a file, by URL: texture.png, texture.tres, texture.shd, ... "
    "(any format's name or ending; its options in the query string, as for export)",
    responses={200: {"content": {"application/octet-stream": {}}}},
)
async def ramp_texture(
    ramp_id: RampId, ext: str, store: RampStoreDep, request: Request, settings: SettingsDep
) -> Response:
    fmt = format_for_extension(ext, "ext")
    options = export_options(request)
    saved = await run_in_threadpool(store.get, ramp_id)
    ramp = parse_ramp(saved.doc)
    return await run_in_threadpool(export_file, settings, [ramp], fmt, options)
