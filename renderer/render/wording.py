"""pydantic's error types in this project's words: the one table.

``params.describe`` turns a pydantic error into a ShadeTableError (the API's 4xx and the CLI's
message both come from it); the words are looked up here, by the error's ``type``. Every type
pydantic-core can report has a row (tests/test_error_mapping.py checks the table against
``pydantic_core.core_schema.ErrorType``), so no library sentence ("Input should be ...",
"Dictionary should have at most ...") can reach a client, whatever a model grows.

A row is a template, filled from the error's ``ctx`` plus ``got`` (the value sent, shortened)
and ``count`` (its length, for a list, a dict or a string); or a function of those.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

_OBJECT = "must be an object, got {got}"
_LIST = "must be a list, got {got}"
_WHOLE = "must be a whole number, got {got}"
_NUMBER = "must be a number, got {got}"
_TEXT = "must be text, got {got}"
_BOOL = "must be true or false, got {got}"
_DATE = "must be a date (YYYY-MM-DD), got {got}"
_TIME = "must be a time of day (HH:MM:SS), got {got}"
_DATETIME = "must be a date and time (ISO 8601), got {got}"
_DURATION = "must be a duration, got {got}"
_URL = "must be a URL, got {got}"
_UUID = "must be a UUID, got {got}"
_DECIMAL = "must be a decimal number, got {got}"
_CALL = "must be the arguments of a call"
_DEEP = "nests too deeply"
_VALUE = "is not a valid value, got {got}"


def _at_least_chars(ctx: Mapping[str, Any]) -> str:
    n = ctx.get("min_length", 1)
    return "must not be empty" if n == 1 else f"must be at least {n} characters"


def _key(ctx: Mapping[str, Any]) -> str:
    return str(ctx.get("discriminator", "kind")).strip("'\"")


def _tag(ctx: Mapping[str, Any]) -> str:
    tags = ctx.get("expected_tags", "")
    return f"its {_key(ctx)!r} must be one of {tags}, got {ctx.get('tag', '')!r}"


def _no_tag(ctx: Mapping[str, Any]) -> str:
    return f"needs {_key(ctx)!r}, which says what kind it is"


Row = str | Callable[[Mapping[str, Any]], str]

#: pydantic error type -> our words (``describe`` picks the error class and the field)
WORDS: dict[str, Row] = {
    # structure
    "missing": "missing",
    "extra_forbidden": "unknown field {name!r}",
    "no_such_attribute": "unknown field {name!r}",
    "frozen_field": "can't be changed",
    "frozen_instance": "can't be changed",
    "invalid_key": "must have text keys",
    "get_attribute_error": "could not be read",
    "default_factory_not_called": "has no default here",
    "missing_sentinel_error": "must be left out",
    "recursion_loop": _DEEP,
    "recursion_depth_exceeded": _DEEP,
    "json_invalid": "is not valid JSON",
    "json_type": "must be JSON text, got {got}",
    "needs_python_object": "must be a value JSON can hold",
    # objects
    "model_type": _OBJECT,
    "model_attributes_type": _OBJECT,
    "dataclass_type": _OBJECT,
    "dataclass_exact_type": _OBJECT,
    "named_tuple_type": _OBJECT,
    "dict_type": _OBJECT,
    "mapping_type": _OBJECT,
    "frozen_dict_type": _OBJECT,
    "ordered_dict_type": _OBJECT,
    "counter_type": _OBJECT,
    # lists
    "list_type": _LIST,
    "tuple_type": _LIST,
    "set_type": _LIST,
    "frozen_set_type": _LIST,
    "deque_type": _LIST,
    "iterable_type": _LIST,
    "iteration_error": "could not be read as a list",
    "set_item_not_hashable": "holds an item that can't be in a set",
    "too_short": "must have at least {min_length} item(s), got {count}",
    "too_long": "has {count} items, over the limit of {max_length}",
    # numbers
    "none_required": "must be null, got {got}",
    "greater_than": "must be more than {gt}, got {got}",
    "greater_than_equal": "must be at least {ge}, got {got}",
    "less_than": "must be less than {lt}, got {got}",
    "less_than_equal": "must be at most {le}, got {got}",
    "multiple_of": "must be a multiple of {multiple_of}, got {got}",
    "finite_number": "must be a finite number, got {got}",
    "int_type": _WHOLE,
    "int_parsing": _WHOLE,
    "int_from_float": _WHOLE,
    "int_parsing_size": "is too large a number, got {got}",
    "float_type": _NUMBER,
    "float_parsing": _NUMBER,
    "decimal_type": _DECIMAL,
    "decimal_parsing": _DECIMAL,
    "decimal_max_digits": "must have at most {max_digits} digits, got {got}",
    "decimal_max_places": "must have at most {decimal_places} decimal places, got {got}",
    "decimal_whole_digits": "must have at most {whole_digits} digits before the point, got {got}",
    "fraction_type": "must be a fraction, got {got}",
    "fraction_parsing": "must be a fraction, got {got}",
    "complex_type": "must be a complex number, got {got}",
    "complex_str_parsing": "must be a complex number, got {got}",
    # text
    "string_type": _TEXT,
    "string_unicode": "must be Unicode text",
    "string_too_short": _at_least_chars,
    "string_too_long": "must be at most {max_length} characters",
    "string_pattern_mismatch": "must match the pattern {pattern}, got {got}",
    "string_not_ascii": "must be ASCII text, got {got}",
    "bytes_type": "must be bytes, got {got}",
    "bytes_too_short": "must be at least {min_length} bytes",
    "bytes_too_long": "must be at most {max_length} bytes",
    "bytes_invalid_encoding": "is not valid {encoding}",
    "url_type": _URL,
    "url_parsing": _URL,
    "url_syntax_violation": _URL,
    "url_too_long": "must be at most {max_length} characters",
    "url_scheme": "must be a URL starting with {expected_schemes}, got {got}",
    "uuid_type": _UUID,
    "uuid_parsing": _UUID,
    "uuid_version": "must be a version {expected_version} UUID, got {got}",
    # choices
    "bool_type": _BOOL,
    "bool_parsing": _BOOL,
    "literal_error": "must be one of {expected}, got {got}",
    "enum": "must be one of {expected}, got {got}",
    "union_tag_invalid": _tag,
    "union_tag_not_found": _no_tag,
    "ellipsis_error": _VALUE,
    "is_instance_of": _VALUE,
    "is_subclass_of": _VALUE,
    "callable_type": _VALUE,
    "value_error": _VALUE,
    "assertion_error": _VALUE,
    # dates and times
    "date_type": _DATE,
    "date_parsing": _DATE,
    "date_from_datetime_parsing": _DATE,
    "date_from_datetime_inexact": "must be a date without a time, got {got}",
    "date_past": "must be a date in the past, got {got}",
    "date_future": "must be a date in the future, got {got}",
    "time_type": _TIME,
    "time_parsing": _TIME,
    "datetime_type": _DATETIME,
    "datetime_parsing": _DATETIME,
    "datetime_object_invalid": _DATETIME,
    "datetime_from_date_parsing": _DATETIME,
    "datetime_past": "must be in the past, got {got}",
    "datetime_future": "must be in the future, got {got}",
    "timezone_naive": "must have no time zone, got {got}",
    "timezone_aware": "must have a time zone, got {got}",
    "timezone_offset": "must have the time zone offset {tz_expected}, got {got}",
    "time_delta_type": _DURATION,
    "time_delta_parsing": _DURATION,
    # calls (validated functions: none of the API's models has one)
    "arguments_type": _CALL,
    "missing_argument": "missing",
    "missing_keyword_only_argument": "missing",
    "missing_positional_only_argument": "missing",
    "unexpected_keyword_argument": "unknown field {name!r}",
    "unexpected_positional_argument": _CALL,
    "multiple_argument_values": "given twice",
}


class _Blank(dict):
    """A ctx that reads a key pydantic didn't give as empty, never as a KeyError."""

    def __missing__(self, key: str) -> str:
        return ""


def words(kind: str, ctx: Mapping[str, Any], **extra: Any) -> str:
    """The row of ``kind`` filled in (an unknown kind: the value's words, never pydantic's)."""
    row = WORDS.get(kind, _VALUE)
    values = _Blank({**ctx, **extra})
    return row(values) if callable(row) else row.format_map(values)
