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
    """Input over a configured limit (size, triangles, stops, image size)."""

    code = "too_large"
