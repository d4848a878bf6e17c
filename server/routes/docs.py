"""Interactive API docs: ``/docs`` (Swagger UI) and ``/redoc`` (ReDoc).

FastAPI's own pages load their scripts from a CDN, so they are blank on a machine without
internet. These pages load the same scripts from the app itself, out of the installed
``fastapi-offline`` package (Swagger UI and ReDoc's standalone bundle): no request leaves the
machine. ``create_app`` turns FastAPI's pages off (``docs_url=None, redoc_url=None``).
"""

from importlib.resources import files
from pathlib import Path

from fastapi import APIRouter, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import FileResponse, HTMLResponse
from starlette.exceptions import HTTPException

router = APIRouter(include_in_schema=False)

ASSETS = "/docs-assets"
# The files the two pages load; nothing else of the package is served.
ASSET_TYPES = {
    "swagger-ui-bundle.js": "text/javascript; charset=utf-8",
    "swagger-ui.css": "text/css; charset=utf-8",
    "redoc.standalone.js": "text/javascript; charset=utf-8",
    "favicon.png": "image/png",
}
# The pages may load only from this server. ReDoc's sidebar always asks a CDN for a logo; the
# policy makes the browser drop that request instead of sending it (ReDoc then hides the logo).
# The inline styles and the page's inline start-up script are FastAPI's and the bundles' own.
CSP = (
    "default-src 'self'; script-src 'self' 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data:; font-src 'self' data:; worker-src 'self' blob:; connect-src 'self'"
)


def assets_root() -> Path:
    return Path(str(files("fastapi_offline") / "static"))


def _openapi_url(request: Request) -> str:
    return request.scope.get("root_path", "").rstrip("/") + request.app.openapi_url


def _asset(request: Request, name: str) -> str:
    return request.scope.get("root_path", "").rstrip("/") + f"{ASSETS}/{name}"


def _self_only(page: HTMLResponse) -> HTMLResponse:
    page.headers["Content-Security-Policy"] = CSP
    return page


@router.get("/docs")
def swagger_ui(request: Request):
    return _self_only(
        get_swagger_ui_html(
            openapi_url=_openapi_url(request),
            title=f"{request.app.title} · API docs",
            swagger_js_url=_asset(request, "swagger-ui-bundle.js"),
            swagger_css_url=_asset(request, "swagger-ui.css"),
            swagger_favicon_url=_asset(request, "favicon.png"),
            # No badge from the public validator service.
            swagger_ui_parameters={"validatorUrl": None},
        )
    )


@router.get("/redoc")
def redoc(request: Request):
    return _self_only(
        get_redoc_html(
            openapi_url=_openapi_url(request),
            title=f"{request.app.title} · API reference",
            redoc_js_url=_asset(request, "redoc.standalone.js"),
            redoc_favicon_url=_asset(request, "favicon.png"),
            with_google_fonts=False,
        )
    )


@router.get(ASSETS + "/{name}")
def asset(name: str):
    media_type = ASSET_TYPES.get(name)
    path = assets_root() / name
    if media_type is None or not path.is_file():
        raise HTTPException(404, f"no docs asset named {name!r}")
    # The files change only with the package version: let the browser keep them a day.
    return FileResponse(
        path, media_type=media_type, headers={"Cache-Control": "public, max-age=86400"}
    )
