"""Dependency aliases. Handlers declare what they need as ``Annotated`` types from here.

Each is ``async def``: FastAPI runs a plain ``def`` dependency on its thread pool, and a hop
there and back (about a third of a millisecond on a busy 2-core machine) for an attribute read
is most of what these cost; a render request has five of them."""

import secrets
from typing import Annotated

from fastapi import Depends, Header, Request, Response
from fastapi.routing import APIRoute

from renderer.errors import UnauthorizedError
from server.meshes import MeshService
from server.rendering import RenderService
from server.settings import Settings
from server.storage import BlobStore, RampStore


async def _settings(request: Request) -> Settings:
    return request.app.state.settings


async def _ramps(request: Request) -> RampStore:
    return request.app.state.ramps


async def _meshes(request: Request) -> MeshService:
    return request.app.state.meshes


async def _renderer(request: Request) -> RenderService:
    return request.app.state.renderer


async def _blobs(request: Request) -> BlobStore:
    return request.app.state.blobs


def check_api_key(settings: Settings, x_api_key: str | None) -> None:
    expected = settings.api_key
    # Bytes, not str: compare_digest refuses non-ASCII str. Header values arrive latin-1 decoded.
    given = (x_api_key or "").encode("latin-1")
    if expected and not (given and secrets.compare_digest(given, expected.encode())):
        raise UnauthorizedError("this server needs an X-API-Key header for writes", "X-API-Key")


async def require_write_access(
    request: Request,
    x_api_key: Annotated[
        str | None, Header(description="needed for writes when the server sets SHADE_TABLE_API_KEY")
    ] = None,
) -> None:
    check_api_key(request.app.state.settings, x_api_key)


class KeyBeforeBodyRoute(APIRoute):
    """A route that checks the API key before its body is read, when it needs write access.

    FastAPI parses the body (a multipart upload spooled to disk) before it runs any dependency,
    so without this an unauthenticated 60 MiB upload is read whole to be answered 401. The
    dependency still runs afterwards: it is what puts X-API-Key in the OpenAPI document, and it
    keeps a write route safe under any route class.
    """

    def get_route_handler(self):
        handler = super().get_route_handler()
        if not any(d.dependency is require_write_access for d in self.dependencies):
            return handler

        async def key_first(request: Request) -> Response:
            check_api_key(request.app.state.settings, request.headers.get("x-api-key"))
            return await handler(request)

        return key_first


SettingsDep = Annotated[Settings, Depends(_settings)]
RampStoreDep = Annotated[RampStore, Depends(_ramps)]
MeshServiceDep = Annotated[MeshService, Depends(_meshes)]
RendererDep = Annotated[RenderService, Depends(_renderer)]
BlobsDep = Annotated[BlobStore, Depends(_blobs)]
WriteAccess = Depends(require_write_access)
EditToken = Annotated[
    str | None, Header(alias="X-Edit-Token", description="the edit_token returned on create")
]
IfMatch = Annotated[
    str | None,
    Header(
        alias="If-Match",
        description="optional: the version (ETag) you edited, "
        'e.g. "3"; a newer one on the server → 409',
    ),
]
