"""Every exception handler of the service, and the one table from error to HTTP status.

All errors leave as ``{"error": {"code", "message", "field"}}``. The services, the stores and
the renderer raise domain errors (``renderer.errors``) and know nothing of HTTP; ``STATUS`` below
is the only place a status code is chosen for them. What is HTTP itself stays here too:
malformed JSON is 400, a body over the limit 413, request validation 422 naming the field.
The last-resort handler exists so a bug still answers in the same shape; the tests make sure
bad input never reaches it.
"""

import contextlib
import logging
from collections.abc import Iterator
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from renderer.errors import (
    BusyError,
    ConflictError,
    ForbiddenError,
    GoneError,
    LimitError,
    NotFoundError,
    ShadeTableError,
    UnauthorizedError,
    UnsupportedFormatError,
)
from renderer.render import params
from server.settings import Settings
from server.storage import Conflict

log = logging.getLogger("shade_table.server")

# A class not listed takes the status of its nearest listed base (``status_for``).
STATUS: dict[type[ShadeTableError], int] = {
    ShadeTableError: 422,
    UnauthorizedError: 401,
    ForbiddenError: 403,
    NotFoundError: 404,
    ConflictError: 409,
    GoneError: 410,
    LimitError: 413,
    UnsupportedFormatError: 415,
    BusyError: 503,
}


def status_for(exc: ShadeTableError) -> int:
    """The status of the first class in ``exc``'s MRO that the table lists: the most derived
    one wins (a GoneError is a NotFoundError, and 410)."""
    return next(STATUS[cls] for cls in type(exc).__mro__ if cls in STATUS)


def headers_for(exc: ShadeTableError, settings: Settings) -> dict[str, str] | None:
    if isinstance(exc, BusyError):
        return {"Retry-After": str(settings.retry_after_s)}
    if isinstance(exc, Conflict):  # a stale If-Match: the version to reload is the ETag
        return {"ETag": f'"{exc.current_version}"'}
    return None


class HttpError(StarletteHTTPException):
    """A fault in the HTTP request itself (a malformed header, a body over the limit), not in
    what it asks for; its status is HTTP's own. ``field`` names the header or part."""

    def __init__(self, status: int, message: str, field: str | None = None):
        super().__init__(status, message)
        self.field = field


class BodyTooLarge(HttpError):
    """Raised from inside ``receive`` while a body is read. An HTTPException, so FastAPI's
    body parsing lets it through instead of turning it into "error parsing the body"."""

    def __init__(self, limit: int, field: str | None = None):
        super().__init__(413, f"request body is over the limit of {limit} bytes", field)


def error_body(code: str, message: str, field: str | None = None) -> dict:
    return {"error": {"code": code, "message": message, "field": field}}


def error_response(
    status: int,
    code: str,
    message: str,
    field: str | None = None,
    headers: dict[str, str] | None = None,
) -> JSONResponse:
    return JSONResponse(error_body(code, message, field), status_code=status, headers=headers)


@contextlib.contextmanager
def field_prefix(prefix: str) -> Iterator[None]:
    """Name errors from a nested document by their place in the request (``ramp.width``)."""
    try:
        yield
    except ShadeTableError as e:
        e.field = f"{prefix}.{e.field}" if e.field else prefix
        raise


_HTTP_CODES = {
    400: "bad_request",
    401: "unauthorized",
    403: "forbidden",
    404: "not_found",
    405: "method_not_allowed",
    406: "not_acceptable",
    409: "conflict",
    411: "length_required",
    413: "too_large",
    415: "unsupported_media_type",
    422: "invalid_request",
    429: "too_many_requests",
    503: "unavailable",
}


def domain_error_response(exc: ShadeTableError, settings: Settings) -> JSONResponse:
    return error_response(
        status_for(exc), exc.code, exc.message, exc.field, headers_for(exc, settings)
    )


_NOT_AN_OBJECT = {"missing", "model_attributes_type", "model_type", "dict_type"}
#: where a request-validation error's location starts: not part of the field's name
_PLACES = {("body",), ("query",), ("path",), ("header",), ("cookie",), ("form",)}


def _is_form(request: Request) -> bool:
    return request.headers.get("content-type", "").lower().startswith("multipart/form-data")


# Starlette types every handler as taking Exception; each is installed for one class only.
async def _shade_table_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, ShadeTableError)
    return domain_error_response(exc, request.app.state.settings)


async def _validation_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = exc.errors()
    first: dict[str, Any] = (
        errors[0] if errors else {"loc": (), "msg": "invalid request", "type": ""}
    )
    if first.get("type") == "json_invalid":
        ctx = first.get("ctx") or {}
        detail = ctx.get("error", "")
        return error_response(
            400,
            "malformed_json",
            f"the body is not valid JSON{': ' + str(detail) if detail else ''}",
        )
    loc = tuple(first.get("loc", ()))
    if loc == ("body",) and first.get("type") in _NOT_AN_OBJECT:
        msg = (
            "the request body is missing: send a JSON object (Content-Type: application/json)"
            if first.get("type") == "missing"
            else "the request body must be a JSON object (Content-Type: application/json)"
        )
        return error_response(422, "invalid_request", msg)
    # The same words (and the same 413 for a number over its limit) as the CLI gets.
    error = params.describe({**first, "loc": loc[1:] if tuple(loc[:1]) in _PLACES else loc})
    if _is_form(request) and first.get("type") == "value_error" and error.field:
        # FastAPI's UploadFile check: the part came without a file name, so as text
        error = params.ParamsError(
            "must be a file: send it as a form part with a file name "
            '(Content-Disposition: form-data; name="file"; filename="...")',
            error.field,
        )
    if len(errors) > 1:
        error.message += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    return await _shade_table_error(request, error)


async def _http_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    code = _HTTP_CODES.get(exc.status_code, "error")
    message = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
    if exc.status_code == 404 and message == "Not Found":
        message = f"no such path: {request.url.path}"
    field = exc.field if isinstance(exc, HttpError) else None
    headers = dict(exc.headers or {})
    if exc.status_code == 413:
        headers["Connection"] = "close"
    return error_response(exc.status_code, code, message, field, headers or None)


async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unhandled error on %s %s", request.method, request.url.path)
    return error_response(500, "internal_error", "internal error; the server log has details")


def install(app: FastAPI) -> None:
    app.add_exception_handler(ShadeTableError, _shade_table_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    app.add_exception_handler(Exception, _unexpected)
