"""The result of one render, shared by the pipeline and the worker (no GL import)."""

from dataclasses import dataclass, field

import numpy as np


@dataclass
class RenderResult:
    """image: (h, w, 4) uint8 sRGB RGBA, top row first. timings: milliseconds: ``geometry``
    (the G-buffer passes; 0 when ``info["gbuffer_hit"]``), ``composite`` (table lookup,
    resolve, encode), ``draw`` (their sum), ``upload``, ``readback``, ``total``; the worker
    adds ``queue`` and ``ipc`` (the time spent crossing to the render process and back)."""

    image: np.ndarray
    timings: dict[str, float]
    info: dict = field(default_factory=dict)
