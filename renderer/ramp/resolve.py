"""Ramp references, resolved the one way: the API, the CLI, sheets, turntables and
``material_ramps`` all call ``resolve``.

A reference is an inline document (validated, or a plain mapping from a file), a preset id, or
a name no preset has, which only the caller can look up: the server's saved-ramp library, the
CLI's ramp files. ``lookup`` is that step, given by the caller; it returns the ramp or ``None``
for a name it doesn't know.
"""

from collections.abc import Callable, Mapping

from renderer.errors import NotFoundError, ShadeTableError
from renderer.ramp import presets
from renderer.ramp.model import Ramp

#: The ramp of a request that names none.
DEFAULT_RAMP = "lander-two-tone"

#: Name -> ramp, or None when the name names nothing there.
Lookup = Callable[[str], Ramp | None]


def no_lookup(name: str) -> None:
    """For callers with presets only."""
    return None


def resolve(ref: object, lookup: Lookup = no_lookup, field: str = "ramp") -> Ramp:
    """A ``Ramp`` for ``ref``: an object with ``to_ramp()`` (the request's ``RampDocument``,
    already checked), a mapping (a ramp document), a preset id or a name ``lookup`` knows;
    ``None`` is the default ramp."""
    if ref is None:
        return presets.PRESETS[DEFAULT_RAMP]
    to_ramp = getattr(ref, "to_ramp", None)
    if callable(to_ramp):
        return to_ramp()
    if isinstance(ref, Mapping):
        return Ramp.from_dict(ref)
    if not isinstance(ref, str):
        raise ShadeTableError("must be a ramp document or a preset or saved-ramp id", field)
    if (preset := presets.PRESETS.get(ref)) is not None:
        return preset
    if (found := lookup(ref)) is not None:
        return found
    raise NotFoundError(f"no saved ramp or preset with id {ref!r:.80}", field)


def resolve_all(refs: Mapping[str, object], lookup: Lookup, field: str) -> dict[str, Ramp]:
    """``{key: ramp}`` for a mapping of references (``material_ramps``), each error naming
    ``field.key``."""
    return {key: resolve(ref, lookup, f"{field}.{key}") for key, ref in refs.items()}
