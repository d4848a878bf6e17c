"""Request-body limits, enforced while the body streams in.

A pure ASGI middleware: a declared ``Content-Length`` over the limit is answered with 413 before
a byte of the body is read (with ``Expect: 100-continue`` the client never sends it); otherwise
``receive`` counts bytes and raises ``BodyTooLarge`` the moment the count passes the limit, so a
chunked body, or one whose Content-Length lies, is cut off early too. Upload routes get
``max_upload_bytes``; every other route ``max_body_bytes``.
"""

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.errors import BodyTooLarge, error_response


class BodyLimitMiddleware:
    def __init__(
        self, app: ASGIApp, default_limit: int, upload_limit: int, upload_paths: frozenset[str]
    ):
        self.app = app
        self.default_limit = default_limit
        self.upload_limit = upload_limit
        self.upload_paths = upload_paths

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD", "OPTIONS"):
            await self.app(scope, receive, send)
            return
        path = scope.get("path", "")
        upload = path in self.upload_paths
        limit = self.upload_limit if upload else self.default_limit
        field = "file" if upload else None
        declared = None
        for name, value in scope.get("headers", ()):
            if name == b"content-length":
                try:
                    declared = int(value)
                except ValueError:
                    declared = None
                break
        if declared is not None and declared > limit:
            response = error_response(
                413,
                "too_large",
                f"the request body ({declared} bytes) is over the limit of {limit} bytes",
                field,
                headers={"Connection": "close"},
            )
            await response(scope, receive, send)
            return

        received = 0

        async def limited_receive() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    raise BodyTooLarge(limit, field)
            return message

        await self.app(scope, limited_receive, send)
