"""What the stores refuse, as the domain errors the server maps to HTTP in one place.

The messages name the record in words; ``field`` is the part of the request that the caller
has to change (the id, the edit token, the version they edited).
"""

from renderer.errors import ConflictError, ForbiddenError, NotFoundError

SHOWN_ID = 64  # ids come from the caller: a megabyte "id" is not echoed back whole


def _shown(ident: str) -> str:
    return repr(ident if len(ident) <= SHOWN_ID else ident[:SHOWN_ID] + "…")


class NotFound(NotFoundError):
    """No stored record of this kind has this id."""

    def __init__(self, kind: str, ident: str, field: str | None = "id"):
        super().__init__(f"no {kind} with id {_shown(ident)}", field)


class Forbidden(ForbiddenError):
    """The edit token is missing or is not this record's."""

    def __init__(self, kind: str, ident: str):
        super().__init__(
            f"the edit token (X-Edit-Token) is missing or wrong for {kind} {_shown(ident)}",
            "X-Edit-Token",
        )


class Conflict(ConflictError):
    """A conditional write against a version that is no longer the current one."""

    def __init__(
        self, kind: str, ident: str, current_version: int, expected_version: int | None = None
    ):
        expected = "" if expected_version is None else f", not {expected_version}"
        super().__init__(
            f"{kind} {_shown(ident)} is at version {current_version}{expected}: "
            f"reload it and apply your edit again",
            "If-Match",
        )
        self.current_version = current_version
