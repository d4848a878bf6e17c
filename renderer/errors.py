"""Errors that carry a stable code, a message for people and the offending field.

The server maps each class to an HTTP status and the CLI prints ``message`` on one line; neither
needs to parse text.
"""


class ShadeTableError(ValueError):
    """Bad input that the caller can fix. ``field`` names what was wrong, where known."""

    code = "invalid_input"

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        self.message = message
        self.field = field

    def __str__(self) -> str:
        return f"{self.field}: {self.message}" if self.field else self.message


class RampError(ShadeTableError):
    code = "invalid_ramp"


class FormatError(ShadeTableError):
    """A ramp file that can't be read, or a format name that doesn't exist."""

    code = "invalid_file"


class UnsupportedFormatError(FormatError):
    code = "unsupported_format"


class MeshError(ShadeTableError):
    """A mesh that can't be drawn: no triangles, non-finite positions, bad indices..."""

    code = "invalid_mesh"


class LimitError(ShadeTableError):
    """Input over a configured limit (size, triangles, stops, image size, cost)."""

    code = "too_large"


class NotFoundError(ShadeTableError):
    """An id or name that names nothing (a mesh, a saved ramp, a preset)."""

    code = "not_found"


class GoneError(NotFoundError):
    """Something that existed but whose stored data is lost."""

    code = "gone"


class ConflictError(ShadeTableError):
    """The request contradicts the current state (a stale version, a built-in to delete)."""

    code = "conflict"


class ForbiddenError(ShadeTableError):
    """The caller may not do this (a wrong or missing edit token)."""

    code = "forbidden"


class UnauthorizedError(ShadeTableError):
    """The caller did not say who it is (a missing or wrong API key)."""

    code = "unauthorized"


class BusyError(ShadeTableError):
    """Not the caller's fault: the service can't take the work now; try again shortly."""

    code = "busy"


def whole_number(
    value: object,
    field: str,
    lo: int,
    hi: int,
    error: type[ShadeTableError] = ShadeTableError,
    unit: str = "",
) -> int:
    """A JSON number that must be a whole number in [lo, hi] (``2.0`` counts; ``2.5``, NaN,
    ±inf and booleans don't). Above ``hi`` is a LimitError, a limit a deployment could raise;
    anything else wrong is ``error``."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or (isinstance(value, float) and not value.is_integer())
    ):
        raise error(f"must be a whole number{unit}, got {value!r:.40}", field)
    if not lo <= value <= hi:
        shown = str(int(value))
        shown = shown if len(shown) <= 12 else f"{shown[:12]}… ({len(shown)} digits)"
        raise (LimitError if value > hi else error)(
            f"must be between {lo} and {hi}{unit}, got {shown}", field
        )
    return int(value)
