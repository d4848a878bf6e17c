"""Ramps: the document model and sampler (``model``), colour encodings (``color``) and the
built-in presets (``presets``)."""

from renderer.ramp.model import Ramp, Stop, sample

__all__ = ["Ramp", "Stop", "sample"]
