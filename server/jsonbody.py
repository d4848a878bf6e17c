"""JSON request bodies: Unicode text only, counts checked before items, big ones off the loop.

``json.loads`` accepts ``"\\ud800"`` (and, in bytes, CESU-8 surrogates) and hands back a str that
no UTF-8 encoder will write: the database, the error response and the PNG text chunk would all
fail on it later, as a 500. Routes made with :class:`JSONRoute` refuse such a body up front as
malformed JSON (400), the way FastAPI reports any other body ``json.loads`` refuses.

A route's body model is parsed and validated here, before FastAPI's handler runs, so that what
grows with the request stays off the event loop: first every count the model declares
(``max_length`` of a list or a dict) and the route's own count checks (a sheet's cells,
registered with :func:`precheck`) are read from the raw JSON, where ``len`` costs nothing and
pydantic would validate each item before counting them; then, for a body over
``INLINE_BYTES``, the parsing and the validation run on the thread pool. FastAPI is handed the
validated model, which it takes as it is (an instance is not validated again).
"""

import email.message
import json
import re
from collections.abc import Callable
from typing import Any

from anyio import CapacityLimiter, to_thread
from fastapi import Request, Response
from fastapi.exceptions import RequestValidationError
from fastapi.params import Form
from fastapi.routing import APIRoute
from pydantic import BaseModel, ValidationError
from starlette.datastructures import FormData
from starlette.exceptions import HTTPException as StarletteHTTPException

from renderer.render import params
from server.errors import HttpError

# A surrogate escape, a raw surrogate (CESU-8), or a NUL (a UTF-16/32 body): only then is the
# parsed document walked.
_SURROGATE_HINT = re.compile(rb"\\u[dD][89a-fA-F]|\xed[\xa0-\xbf]|\x00")

#: bodies up to this size are parsed and validated on the loop (the thread-pool hop costs more
#: than they do); bigger ones on the thread pool. The body limit (max_body_bytes) bounds both.
INLINE_BYTES = 64 * 1024

#: big bodies parsed at once: each holds the GIL for most of its work, and thirty threads at it
#: left the event loop one turn in thirty (30 textured renders with 1.9 MB images: /api/health
#: 1.9 s); the rest wait their turn off the loop
BIG_BODIES_AT_ONCE = 2


def _big_bodies(request: Request) -> CapacityLimiter:
    """The app's limiter, made on first use (in its event loop, as anyio needs)."""
    state = request.app.state
    if getattr(state, "big_bodies", None) is None:
        state.big_bodies = CapacityLimiter(BIG_BODIES_AT_ONCE)
    return state.big_bodies


#: a route's count checks on the raw document: (document, settings) -> None, or raise
Precheck = Callable[[Any, Any], None]
_PRECHECKS: dict[type[BaseModel], Precheck] = {}


def precheck(model: type[BaseModel]) -> Callable[[Precheck], Precheck]:
    """Register ``fn(doc, settings)`` to run on ``model``'s raw JSON before it is validated."""

    def register(fn: Precheck) -> Precheck:
        _PRECHECKS[model] = fn
        return fn

    return register


def loads(body: bytes) -> object:
    doc = json.loads(body)
    hint = _SURROGATE_HINT.search(body)
    if hint:
        try:
            json.dumps(doc, ensure_ascii=False).encode("utf-8")
        except UnicodeEncodeError:
            raise json.JSONDecodeError(
                "a string holds an unpaired UTF-16 surrogate, which is not Unicode text",
                body.decode("utf-8", "replace"),
                hint.start(),
            ) from None
    return doc


def _max_length(info: Any) -> int | None:
    return next((m.max_length for m in info.metadata if hasattr(m, "max_length")), None)


def check_counts(model: type[BaseModel], doc: object, loc: tuple = ()) -> None:
    """Every list or dict of ``doc`` that ``model`` caps (``max_length``), and those of its
    sub-models, counted before a single item is validated; over: the error validation would
    give, from the same table (params.describe)."""
    if not isinstance(doc, dict):
        return
    for name, info in model.model_fields.items():
        raw = doc.get(info.alias or name)
        if not isinstance(raw, (list, dict)):
            continue
        limit = _max_length(info)
        if limit is not None and len(raw) > limit:
            raise params.describe(
                {
                    "type": "too_long",
                    "loc": (*loc, name),
                    "input": raw,
                    "ctx": {"max_length": limit},
                }
            )
        inner, _ = params.unwrap(info.annotation)
        if params.is_model(inner):
            check_counts(inner, raw, (*loc, name))


def _json_invalid(e: json.JSONDecodeError) -> RequestValidationError:
    """FastAPI's own error for a body json.loads refuses (errors.py words it)."""
    return RequestValidationError(
        [
            {
                "type": "json_invalid",
                "loc": ("body", e.pos),
                "msg": "JSON decode error",
                "input": {},
                "ctx": {"error": e.msg},
            }
        ]
    )


def parse(model: type[BaseModel], body: bytes, settings: Any) -> BaseModel:
    """``body`` -> a validated ``model``: counts first, then the items."""
    try:
        doc = loads(body)
    except json.JSONDecodeError as e:
        raise _json_invalid(e) from None
    except (UnicodeDecodeError, RecursionError):  # as FastAPI: not JSON it can read
        raise _json_invalid(json.JSONDecodeError("not UTF-8 JSON", "", 0)) from None
    check_counts(model, doc)
    if (check := _PRECHECKS.get(model)) is not None:
        check(doc, settings)
    try:
        return model.model_validate(doc)
    except ValidationError as e:
        errors = e.errors(include_url=False)
        raise RequestValidationError(
            [{**err, "loc": ("body", *err["loc"])} for err in errors]
        ) from None


def _is_json(content_type: str | None) -> bool:
    """FastAPI's test: no Content-Type, or application/json or application/*+json."""
    if not content_type:
        return True
    message = email.message.Message()
    message["content-type"] = content_type
    subtype = message.get_content_subtype()
    return message.get_content_maintype() == "application" and (
        subtype == "json" or subtype.endswith("+json")
    )


#: a multipart upload is one part, ``file``: a form past these is refused as it streams in,
#: before the next part is read (Starlette's defaults, 1,000 of each, let 100,000 fields be
#: parsed and spooled first)
FORM_LIMITS = {"max_fields": 8, "max_files": 1, "max_part_size": 64 * 1024}

#: the form parser's refusal (python-multipart via Starlette) -> ours, by its opening words
_FORM_WORDS = (
    ("Too many fields", "the form has more than {max_fields} fields; send the file alone"),
    ("Too many files", "the form has more than {max_files} file; send one, as the part 'file'"),
    ("Field exceeded", "a form field is over {max_part_size} bytes; send the file with a name"),
    ("The Content-Disposition", "every part of the form needs a Content-Disposition name"),
)


class JSONRequest(Request):
    """The request this project's routes see: JSON read with :func:`loads`, forms capped."""

    async def json(self) -> object:
        if not hasattr(self, "_json"):
            self._json = loads(await self.body())
        return self._json

    async def _capped_form(self, limits: dict[str, int]) -> FormData:
        try:
            return await super().form(**limits)
        except StarletteHTTPException as e:
            if e.status_code != 400:
                raise
            detail = str(e.detail)
            template = next(
                (words for start, words in _FORM_WORDS if detail.startswith(start)),
                "the body is not a multipart form this server can read",
            )
            raise HttpError(400, template.format(**limits), "file") from None

    def form(self, **limits: Any) -> Any:
        """Starlette's form, with FORM_LIMITS as the most any route allows."""
        capped = {k: min(limits.get(k, cap), cap) for k, cap in FORM_LIMITS.items()}
        return self._capped_form(capped)


class JSONRoute(APIRoute):
    """An APIRoute whose JSON body is parsed with :func:`loads` and validated by :func:`parse`
    (off the loop when it is big) before FastAPI's handler runs."""

    def body_model(self) -> type[BaseModel] | None:
        """The model of the route's one JSON body, or None (no body, a form, several)."""
        bodies = self.dependant.body_params
        if len(bodies) != 1 or self.body_field is None:
            return None
        field = bodies[0]
        if getattr(field.field_info, "embed", False) or isinstance(field.field_info, Form):
            return None
        model = field.field_info.annotation
        return model if isinstance(model, type) and issubclass(model, BaseModel) else None

    def get_route_handler(self):
        handler = super().get_route_handler()
        model = self.body_model()

        async def route_handler(request: Request) -> Response:
            request = JSONRequest(request.scope, request.receive)
            if model is not None and _is_json(request.headers.get("content-type")):
                body = await request.body()
                if body:
                    settings = request.app.state.settings
                    if len(body) > INLINE_BYTES:
                        request._json = await to_thread.run_sync(
                            parse, model, body, settings, limiter=_big_bodies(request)
                        )
                    else:
                        request._json = parse(model, body, settings)
            return await handler(request)

        return route_handler
