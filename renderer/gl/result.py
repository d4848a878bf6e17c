"""The result of one render, shared by the pipeline and the worker (no GL import)."""

from dataclasses import asdict, dataclass, field

import numpy as np


@dataclass
class Timings:
    """Where a render's time went, in milliseconds, under one set of names from the GL passes
    to the HTTP response (its JSON ``timings`` and its ``Server-Timing`` header)."""

    upload_ms: float = 0.0  # the mesh to the GPU; 0 when it was cached
    geometry_ms: float = 0.0  # the G-buffer passes; 0 when the G-buffer was reused
    composite_ms: float = 0.0  # shade-table lookup, resolve, background, sRGB encode
    readback_ms: float = 0.0  # the image back from the GPU
    render_ms: float = 0.0  # all of the above: the render process's own time
    ipc_ms: float = 0.0  # crossing to the render process and back (the worker adds it)
    queue_ms: float = 0.0  # waiting behind other renders (the worker adds it)
    total_ms: float = 0.0  # submitted to answered, in the worker

    def as_dict(self) -> dict[str, float]:
        return {k: round(v, 3) for k, v in asdict(self).items()}

    def server_timing(self, **more: float) -> str:
        """The ``Server-Timing`` header (W3C): each phase with its duration."""
        phases = {**self.as_dict(), **more}
        return ", ".join(f"{k.removesuffix('_ms')};dur={v:.1f}" for k, v in phases.items())


@dataclass
class RenderResult:
    """image: (h, w, 4) uint8 sRGB RGBA, top row first; where the time went; and ``info``:
    cache_hit, gbuffer_hit, msaa, supersample, triangles, vertices."""

    image: np.ndarray
    timings: Timings
    info: dict = field(default_factory=dict)
