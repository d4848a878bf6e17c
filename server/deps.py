"""Dependency aliases. Handlers declare what they need as ``Annotated`` types from here."""

import secrets
from typing import Annotated

from fastapi import Depends, Header, Request

from server.errors import ApiError
from server.meshes import MeshService
from server.rendering import RenderService
from server.settings import Settings
from server.storage import BlobStore, RampStore


def _settings(request: Request) -> Settings:
    return request.app.state.settings


def _ramps(request: Request) -> RampStore:
    return request.app.state.ramps


def _meshes(request: Request) -> MeshService:
    return request.app.state.meshes


def _renderer(request: Request) -> RenderService:
    return request.app.state.renderer


def _blobs(request: Request) -> BlobStore:
    return request.app.state.blobs


def require_write_access(
    request: Request,
    x_api_key: Annotated[str | None, Header(description="needed for writes when the server "
                                            "sets SHADE_TABLE_API_KEY")] = None,
) -> None:
    expected = request.app.state.settings.api_key
    # Bytes, not str: compare_digest refuses non-ASCII str. Header values arrive latin-1 decoded.
    given = (x_api_key or "").encode("latin-1")
    if expected and not (given and secrets.compare_digest(given, expected.encode())):
        raise ApiError(401, "unauthorized", "this server needs an X-API-Key header for writes",
                       "X-API-Key")


SettingsDep = Annotated[Settings, Depends(_settings)]
RampStoreDep = Annotated[RampStore, Depends(_ramps)]
MeshServiceDep = Annotated[MeshService, Depends(_meshes)]
RendererDep = Annotated[RenderService, Depends(_renderer)]
BlobsDep = Annotated[BlobStore, Depends(_blobs)]
WriteAccess = Depends(require_write_access)
EditToken = Annotated[str | None, Header(alias="X-Edit-Token",
                                         description="the edit_token returned on create")]
IfMatch = Annotated[str | None, Header(alias="If-Match",
                                       description='optional: the version (ETag) you edited, '
                                       'e.g. "3"; a newer one on the server → 409')]
