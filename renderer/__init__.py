"""shade-table's non-HTTP core: ramps, ramp file formats, meshes and (in ``renderer.gl``) the
cel-shading pipeline.

Importing this package, or ``renderer.ramp``, never imports moderngl or creates a GL context;
only ``renderer.gl`` does.
"""

from renderer.errors import FormatError, LimitError, MeshError, RampError, ShadeTableError
from renderer.ramp.model import Ramp, Stop, sample

__all__ = [
    "FormatError",
    "LimitError",
    "MeshError",
    "Ramp",
    "RampError",
    "ShadeTableError",
    "Stop",
    "sample",
]
