"""The ramp document itself (docs/DESIGN.md §2) as a file: versioned JSON."""

import json

from renderer.errors import RampError
from renderer.formats.base import Format, FormatError, LimitError, as_format_error, decode_text
from renderer.ramp.model import Ramp

MAX_JSON_BYTES = 1024 * 1024


def write_json(ramp: Ramp) -> bytes:
    return (json.dumps(ramp.to_dict(), indent=2) + "\n").encode("utf-8")


def read_json(data: bytes) -> Ramp:
    if isinstance(data, bytes | bytearray) and len(data) > MAX_JSON_BYTES:
        raise LimitError(
            f"{len(data)} bytes is over the limit of {MAX_JSON_BYTES} for a ramp document", "file"
        )
    text = decode_text(data, "JSON")
    try:
        doc = json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as exc:
        raise FormatError(
            f"not valid JSON: {exc.msg}", f"line {exc.lineno}, column {exc.colno}"
        ) from None
    except RecursionError:
        raise FormatError("not a ramp document: nested too deeply", "file") from None
    if "\\u" in text:  # "\\ud800" decodes to a str no UTF-8 encoder will write
        try:
            json.dumps(doc, ensure_ascii=False).encode("utf-8")
        except UnicodeEncodeError:
            raise FormatError(
                "not Unicode text: a string holds an unpaired surrogate", "file"
            ) from None
    try:
        return Ramp.from_dict(doc)
    except RampError as exc:
        raise as_format_error(exc) from None


def _refuse_constant(name: str):
    raise FormatError(f"{name} is not a number a ramp can hold", "file")


FORMATS = {
    "json": Format(
        name="json",
        extension=".json",
        media_type="application/json",
        description="the shade-table ramp document (version 1), as the API takes it",
        write=write_json,
        read=read_json,
        lossy="colours are 8-bit hex (#rrggbbaa), as in every ramp document",
    ),
}
