"""Limits, declared once, beside the code that applies them.

Each budget is a field of its subsystem's limits dataclass (``MeshLimits`` in
``renderer/mesh/_types.py``, ``RenderLimits`` in ``renderer/render/cost.py``, the server's own
in ``server/settings.py``), declared with :func:`limit`: its default, what it bounds, its unit,
its bounds and the name of its server setting. Everything else is made from these
declarations: the server's ``Settings`` fields (env ``SHADE_TABLE_<SETTING>``), ``/api/health``
→ ``limits``, and the tables in README.md and docs/DESIGN.md (``tools/limits_table.py``). So a
new limit is one ``limit(...)`` field, and no figure is stated twice.

Plain dataclasses, no pydantic or server import: ``renderer/`` uses them without a server.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

_KEY = "shade_table_limit"


@dataclass(frozen=True)
class Limit:
    """One declared limit, as the server and the docs read it."""

    setting: str  # the setting's name; env SHADE_TABLE_<SETTING upper-cased>
    attribute: str  # the field of ``owner`` that holds it
    owner: type  # the limits dataclass it is declared in
    reader: str  # who applies it, in words, for the docs
    default: int | float
    description: str  # what it bounds, in the words a user reads in the docs and settings
    unit: str  # "bytes", "s", or what is counted ("triangles", "pixels", ...)
    ge: int | float | None = None
    gt: int | float | None = None
    le: int | float | None = None

    @property
    def type(self) -> type:
        return type(self.default)

    @property
    def env(self) -> str:
        return f"SHADE_TABLE_{self.setting.upper()}"


@dataclass(frozen=True)
class _Declared:
    description: str
    unit: str
    setting: str | None
    reader: str | None
    ge: int | float | None
    gt: int | float | None
    le: int | float | None


def limit(
    default: int | float,
    description: str,
    *,
    unit: str,
    setting: str | None = None,
    reader: str | None = None,
    ge: int | float | None = None,
    gt: int | float | None = None,
    le: int | float | None = None,
) -> Any:
    """A limits-dataclass field: ``max_triangles: int = limit(5_000_000, "...", unit=...)``.

    ``setting`` names the server setting when it differs from the field's name; ``reader``
    overrides the dataclass's reader for this one limit. Without bounds an int must be ≥ 1 and
    a float > 0 (a limit of nothing would refuse everything)."""
    if ge is None and gt is None:
        if isinstance(default, int):
            ge = 1
        else:
            gt = 0
    spec = _Declared(description, unit, setting, reader, ge, gt, le)
    return dataclasses.field(default=default, metadata={_KEY: spec})


def declared(owner: type, reader: str) -> tuple[Limit, ...]:
    """The limits of a dataclass whose every field is a :func:`limit`, in field order."""
    found = []
    for f in dataclasses.fields(owner):
        spec = f.metadata.get(_KEY)
        if spec is None:
            raise TypeError(f"{owner.__name__}.{f.name} is not declared with limit()")
        found.append(
            Limit(
                spec.setting or f.name,
                f.name,
                owner,
                spec.reader or reader,
                f.default,  # type: ignore[arg-type]  # limit() always gives one
                spec.description,
                spec.unit,
                spec.ge,
                spec.gt,
                spec.le,
            )
        )
    return tuple(found)


def setting_of(owner: type, attribute: str) -> str:
    """The setting name of one field, for messages that name the limit a request broke."""
    for f in dataclasses.fields(owner):
        if f.name == attribute:
            spec = f.metadata.get(_KEY)
            return (spec.setting if spec else None) or f.name
    raise AttributeError(f"{owner.__name__} has no limit {attribute!r}")
