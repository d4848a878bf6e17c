"""Writer options as typed specs: what each format's ``options`` holds, validated in one place.

An ``Option`` says its type (int, float, choice, bool or string), its range or choices, its
default and what it does, and, where it drives an export's size, how (``cost``, in words; the
format's ``cost`` function is the arithmetic). ``resolve`` turns what a client sent (strings,
from a query string or ``-O key=value``, or JSON values) into the writer's typed keyword
arguments, defaults filled in; every refusal is an ``OptionError`` naming the option. Writers
take what ``resolve`` gives them and parse nothing themselves.
"""

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Literal

from renderer.errors import FormatError, LimitError
from renderer.ramp.model import ENCODINGS, MAPPINGS, MAX_WIDTH, MIN_WIDTH

Kind = Literal["int", "float", "choice", "bool", "string"]

# ASCII digits only ("²".isdigit() is true, but int() refuses it), and few enough of them that
# no int(str) ever meets Python's 4300-digit limit.
_INTEGER = re.compile(r"[+-]?[0-9]{1,4000}")
_NUMBER = re.compile(r"[+-]?([0-9]{1,18}(\.[0-9]{0,18})?|\.[0-9]{1,18})([eE][+-]?[0-9]{1,3})?")
_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")
#: the words a nullable option takes for "none" (the tam's ``cross_from``)
NONE_WORDS = ("none", "null", "never")
MAX_STRING = 200


class OptionError(FormatError):
    """A writer option that is not one of the format's, or a value outside its spec (the
    code stays FormatError's ``invalid_file``, as clients have seen it for bad options)."""


class OptionLimitError(LimitError):
    """A number over the top of an option's range (413, like every limit)."""


@dataclass(frozen=True)
class Option:
    name: str
    kind: Kind
    description: str
    default: object = None
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()
    #: ``None`` is a value (written as one of ``NONE_WORDS``), not "use the default"
    nullable: bool = False
    #: no default: the request must give it
    required: bool = False
    #: the default in words, when it depends on the request (``width``: the ramp's)
    default_text: str = ""
    #: how the option drives the export's bytes or work, in words; "" when it doesn't
    cost: str = ""
    #: a further check on a value of the right type (a CSS selector, a C identifier...):
    #: returns the value to use, or raises ``OptionError`` naming the option
    check: Callable[[object], object] | None = field(default=None, compare=False)

    def parse(self, value: object) -> object:
        """A sent value as the writer's type; ``OptionError`` naming this option otherwise."""
        if isinstance(value, str):
            value = value.strip()
        if self.nullable and (
            value is None or (isinstance(value, str) and value.lower() in NONE_WORDS)
        ):
            return None
        parsed = _PARSERS[self.kind](self, value)
        return self.check(parsed) if self.check else parsed

    def range_text(self) -> str:
        """The accepted values in our words: ``16..4096``, ``clamped or half_lambert``."""
        if self.kind == "choice":
            return " or ".join(self.choices) if len(self.choices) <= 2 else ", ".join(self.choices)
        if self.kind in ("int", "float"):
            text = f"between {self.lo:g} and {self.hi:g}"
            return f"{text}, or none" if self.nullable else text
        if self.kind == "bool":
            return "true or false"
        return f"text of at most {MAX_STRING} characters"

    def describe(self) -> dict:
        """A JSON-ready spec (for ``GET /api/formats``, the editor and the CLI's help)."""
        out: dict = {
            "name": self.name,
            "type": self.kind,
            "description": self.description,
            "default": self.default,
            "required": self.required,
            "nullable": self.nullable,
        }
        if self.kind in ("int", "float"):
            out["min"], out["max"] = _number(self.lo, self.kind), _number(self.hi, self.kind)
        if self.kind == "choice":
            out["choices"] = list(self.choices)
        if self.default_text:
            out["default_text"] = self.default_text
        if self.cost:
            out["cost"] = self.cost
        return out

    def help_text(self) -> str:
        """One line for ``shade-table export --help``."""
        default = self.default_text or ("required" if self.required else f"default {self.default}")
        if self.kind in ("int", "float"):
            values = f"{self.lo:g}..{self.hi:g}" + ("|none" if self.nullable else "")
        elif self.kind == "choice":
            values = "|".join(self.choices)
        else:
            values = self.kind.upper() if self.kind == "string" else "true|false"
        return f"{self.name}={values} ({default}): {self.description}"

    def _refuse(self, value: object) -> OptionError | OptionLimitError:
        """The refusal of ``value``. A number over the top of the range is a ``LimitError``
        (413), as every limit is (``errors.whole_number``): a deployment could raise it."""
        shown = repr(value) if not isinstance(value, str) else f"{value!r:.40}"
        if isinstance(value, int) and len(shown) > 12:  # a 4000-digit number, not all of it
            shown = f"{shown[:12]}… ({len(shown)} digits)"
        message = f"must be {self.range_text()}, got {shown}"
        over = self.hi is not None and isinstance(value, int | float) and value > self.hi
        return (OptionLimitError if over else OptionError)(message, self.name)


def _number(value: float | None, kind: str) -> float | int | None:
    if value is None:
        return None
    return int(value) if kind == "int" else float(value)


def _parse_int(spec: Option, value: object) -> int:
    if (isinstance(value, str) and _INTEGER.fullmatch(value)) or (
        isinstance(value, float) and value.is_integer()
    ):
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int):
        raise OptionError(
            f"must be a whole number, {spec.range_text()}, got {value!r:.40}", spec.name
        )
    if not spec.lo <= value <= spec.hi:  # type: ignore[operator]
        raise spec._refuse(value)
    return value


def _parse_float(spec: Option, value: object) -> float:
    if isinstance(value, str) and _NUMBER.fullmatch(value):
        value = float(value)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise OptionError(f"must be a number, {spec.range_text()}, got {value!r:.40}", spec.name)
    if not spec.lo <= value <= spec.hi:  # type: ignore[operator]
        raise spec._refuse(value)
    return float(value)


def _parse_choice(spec: Option, value: object) -> str:
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)  # channels=3 as JSON
    if not isinstance(value, str) or value not in spec.choices:
        raise spec._refuse(value)
    return value


def _parse_bool(spec: Option, value: object) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.lower() in _TRUE + _FALSE:
        return value.lower() in _TRUE
    raise spec._refuse(value)


def _parse_string(spec: Option, value: object) -> str:
    if not isinstance(value, str) or len(value) > MAX_STRING:
        raise spec._refuse(value)
    return value


_PARSERS: dict[str, Callable[[Option, object], object]] = {
    "int": _parse_int,
    "float": _parse_float,
    "choice": _parse_choice,
    "bool": _parse_bool,
    "string": _parse_string,
}


def specs(*options: Option) -> dict[str, Option]:
    """A format's options by name, in the order given."""
    return {o.name: o for o in options}


# --- options several formats share ---------------------------------------------------------

#: every format takes it (resolve applies it: the ramp is resampled before the writer runs)
WIDTH = Option(
    "width",
    "int",
    "texels in the table: the ramp is resampled to this many first",
    lo=MIN_WIDTH,
    hi=MAX_WIDTH,
    default_text="the ramp's width",
    cost="bytes and work grow with it",
)
MAPPING = Option(
    "mapping",
    "choice",
    "how N·L indexes the table: clamped, u = max(N·L, 0), or half_lambert, for consumers "
    "that index with u = 0.5·N·L + 0.5 (three.js, Unity Toon): the table resampled so it "
    "shades as the clamped one does",
    default="clamped",
    choices=MAPPINGS,
)
ENCODING = Option(
    "encoding",
    "choice",
    "srgb, or linear: linear-light colour channels",
    default="srgb",
    choices=ENCODINGS,
)


def resolve(name: str, options: Mapping[str, Option], given: Mapping[str, object]) -> dict:
    """``given`` checked against a format's ``options`` (plus ``width``): the writer's keyword
    arguments, every option present (defaults filled in; ``width`` is ``None`` for "the
    ramp's"). An option the format doesn't take, a value outside its spec or a required one
    missing is an ``OptionError`` naming it."""
    accepted = {"width": WIDTH, **options}
    for key in given:
        if key not in accepted:
            raise OptionError(
                f"format {name} takes no option {str(key)!r:.40}; it takes {', '.join(accepted)}",
                str(key)[:64],
            )
    out: dict = {}
    for key, spec in accepted.items():
        if key in given and (given[key] is not None or spec.nullable):
            out[key] = spec.parse(given[key])
        elif spec.required:
            raise OptionError(f"format {name} needs {key}: {spec.range_text()}", key)
        else:  # parsed like a sent value, so a default written as text ("1,0,0") is typed too
            out[key] = None if spec.default is None else spec.parse(spec.default)
    return out
