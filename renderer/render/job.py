"""A render request made ready to draw: what the render process is given.

The API and the CLI turn a request into jobs here, before anything is queued: every ramp
reference resolved (``renderer.ramp.resolve``), ``material_ramps`` resolved into documents and
checked against the mesh's materials. The rules between fields of the request itself are the
request model's validators (``renderer.render.params``); its cost is ``renderer.render.cost``.
The render process then draws a job as it is: no lookups, no refusals of its own.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from renderer.ramp.model import Ramp
from renderer.ramp.resolve import Lookup, resolve_all
from renderer.render.params import ParamsError, RampDocument, RenderParams


@dataclass(frozen=True)
class Job:
    """One image: the sampled table (sRGB texels) and parameters whose ``material_ramps``, if
    any, hold documents only."""

    table: np.ndarray
    params: RenderParams


def with_material_documents(params: RenderParams, lookup: Lookup) -> RenderParams:
    """``params`` with every ``material_ramps`` reference (preset, saved id, document) resolved
    into a document, each error naming ``material_ramps.<name>``."""
    refs = params.material_ramps
    if not refs:
        return params
    ramps = resolve_all(refs, lookup, "material_ramps")
    docs = {name: RampDocument.model_validate(ramp.to_dict()) for name, ramp in ramps.items()}
    return params.model_copy(update={"material_ramps": docs})


def check_materials(params: RenderParams, names: Sequence[str]) -> None:
    """Every material that ``material_ramps`` names is one of the mesh's."""
    for name in params.material_ramps or {}:
        if name not in names:
            known = ", ".join(repr(n) for n in list(names)[:20]) or "none"
            raise ParamsError(
                f"the mesh has no material {name!r:.80} (its materials: {known})",
                f"material_ramps.{name}",
            )


def with_target_ramp(params: RenderParams, ramp: Ramp) -> RenderParams:
    """``params`` whose ``target`` carries the ramp drawn: the Blender preview evaluates its
    stops, not the table (renderer/render/targets.py)."""
    if params.target is None:
        return params
    target = params.target.model_copy()
    target._ramp = ramp
    return params.model_copy(update={"target": target})


def jobs(pairs: Iterable[tuple[Ramp, RenderParams]]) -> list[Job]:
    """A job per (ramp, params); each ramp sampled once however many frames use it."""
    sampled: dict[int, tuple[Ramp, np.ndarray]] = {}  # the ramp kept, so its id stays its own
    out = []
    for ramp, params in pairs:
        if id(ramp) not in sampled:
            sampled[id(ramp)] = (ramp, ramp.sample())
        out.append(Job(sampled[id(ramp)][1], with_target_ramp(params, ramp)))
    return out
