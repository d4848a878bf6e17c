"""Every exception handler of the service, in one place.

All errors leave as ``{"error": {"code", "message", "field"}}``. Bad input is a 4xx: renderer
errors map by class (LimitError 413, UnsupportedFormatError 415, other ShadeTableErrors 422),
request validation is 422 naming the field, malformed JSON 400. The last-resort handler exists
so a bug still answers in the same shape; the tests make sure bad input never reaches it.
"""

import contextlib
import logging
from collections.abc import Iterator, Sequence

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from renderer.errors import LimitError, ShadeTableError, UnsupportedFormatError
from renderer.gl.worker import QueueFullError, RenderTimeoutError

log = logging.getLogger("shade_table.server")


class ApiError(Exception):
    """An error the service raises itself (unknown id, wrong token, conflict...)."""

    def __init__(self, status: int, code: str, message: str, field: str | None = None,
                 headers: dict[str, str] | None = None):
        super().__init__(message)
        self.status = status
        self.code = code
        self.message = message
        self.field = field
        self.headers = headers


class BodyTooLarge(StarletteHTTPException):
    """Raised from inside ``receive`` while a body is read. An HTTPException, so FastAPI's
    body parsing lets it through instead of turning it into "error parsing the body"."""

    def __init__(self, limit: int, field: str | None = None):
        super().__init__(413, f"request body is over the limit of {limit} bytes")
        self.limit = limit
        self.field = field


class RenderUnavailable(ApiError):
    def __init__(self, message: str, retry_after: int | None = None, code: str = "unavailable"):
        headers = {"Retry-After": str(retry_after)} if retry_after else None
        super().__init__(503, code, message, None, headers)


def not_found(kind: str, ident: str, field: str | None = None) -> ApiError:
    return ApiError(404, "not_found", f"no {kind} with id {ident!r}", field)


def error_body(code: str, message: str, field: str | None = None) -> dict:
    return {"error": {"code": code, "message": message, "field": field}}


def error_response(status: int, code: str, message: str, field: str | None = None,
                   headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse(error_body(code, message, field), status_code=status, headers=headers)


def field_path(loc: Sequence[str | int]) -> str | None:
    """('body', 'ramp', 'stops', 3, 'color') -> 'ramp.stops[3].color'."""
    parts = list(loc)
    if parts and parts[0] in ("body", "query", "path", "header", "cookie", "form"):
        parts = parts[1:]
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        elif str(p).startswith(("function-", "json-or-python")) or "[" in str(p):
            continue  # pydantic's union/validator branch tags: not a field
        else:
            out += f".{p}" if out else str(p)
    return out or None


@contextlib.contextmanager
def field_prefix(prefix: str) -> Iterator[None]:
    """Name errors from a nested document by their place in the request (``ramp.width``)."""
    try:
        yield
    except ShadeTableError as e:
        e.field = f"{prefix}.{e.field}" if e.field else prefix
        raise


_HTTP_CODES = {
    400: "bad_request", 401: "unauthorized", 403: "forbidden", 404: "not_found",
    405: "method_not_allowed", 406: "not_acceptable", 409: "conflict", 411: "length_required",
    413: "too_large", 415: "unsupported_media_type", 422: "invalid_request",
    429: "too_many_requests", 503: "unavailable",
}


def status_for(exc: ShadeTableError) -> int:
    # The worker's overload errors are LimitErrors (they are limits) but not the caller's fault.
    if isinstance(exc, QueueFullError | RenderTimeoutError):
        return 503
    if isinstance(exc, LimitError):
        return 413
    if isinstance(exc, UnsupportedFormatError):
        return 415
    return 422


async def _shade_table_error(request: Request, exc: ShadeTableError) -> JSONResponse:
    status = status_for(exc)
    headers = None
    if status == 503:
        headers = {"Retry-After": str(request.app.state.settings.retry_after_s)}
    return error_response(status, exc.code, exc.message, exc.field, headers)


async def _api_error(request: Request, exc: ApiError) -> JSONResponse:
    return error_response(exc.status, exc.code, exc.message, exc.field, exc.headers)


async def _validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    errors = exc.errors()
    first = errors[0] if errors else {"loc": (), "msg": "invalid request", "type": ""}
    if first.get("type") == "json_invalid":
        ctx = first.get("ctx") or {}
        detail = ctx.get("error", "")
        return error_response(400, "malformed_json",
                              f"the body is not valid JSON{': ' + str(detail) if detail else ''}")
    loc = tuple(first.get("loc", ()))
    field = field_path(loc)
    msg = first.get("msg", "invalid value")
    if loc == ("body",):
        msg = ("the request body is missing: send a JSON object (Content-Type: application/json)"
               if first.get("type") == "missing" else
               "the request body must be a JSON object (Content-Type: application/json)")
    elif first.get("type") == "missing":
        msg = "missing"
    if len(errors) > 1:
        msg += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    return error_response(422, "invalid_request", msg, field)


async def _http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    code = _HTTP_CODES.get(exc.status_code, "error")
    message = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
    if exc.status_code == 404 and message == "Not Found":
        message = f"no such path: {request.url.path}"
    field = getattr(exc, "field", None)
    headers = dict(exc.headers or {})
    if exc.status_code == 413:
        headers["Connection"] = "close"
    return error_response(exc.status_code, code, message, field, headers or None)


async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unhandled error on %s %s", request.method, request.url.path)
    return error_response(500, "internal_error", "internal error; the server log has details")


def install(app: FastAPI) -> None:
    app.add_exception_handler(ShadeTableError, _shade_table_error)
    app.add_exception_handler(ApiError, _api_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    app.add_exception_handler(Exception, _unexpected)
