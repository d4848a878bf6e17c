"""JSON request bodies that hold only Unicode text.

``json.loads`` accepts ``"\\ud800"`` (and, in bytes, CESU-8 surrogates) and hands back a str that
no UTF-8 encoder will write: the database, the error response and the PNG text chunk would all
fail on it later, as a 500. Routes made with :class:`JSONRoute` refuse such a body up front as
malformed JSON (400), the way FastAPI reports any other body ``json.loads`` refuses.
"""

import json
import re

from fastapi import Request, Response
from fastapi.routing import APIRoute

# A surrogate escape, a raw surrogate (CESU-8), or a NUL (a UTF-16/32 body): only then is the
# parsed document walked.
_SURROGATE_HINT = re.compile(rb"\\u[dD][89a-fA-F]|\xed[\xa0-\xbf]|\x00")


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


class JSONRequest(Request):
    async def json(self) -> object:
        if not hasattr(self, "_json"):
            self._json = loads(await self.body())
        return self._json


class JSONRoute(APIRoute):
    """An APIRoute whose handler parses the body with :func:`loads`."""

    def get_route_handler(self):
        handler = super().get_route_handler()

        async def route_handler(request: Request) -> Response:
            return await handler(JSONRequest(request.scope, request.receive))

        return route_handler
