"""Meshes as plain arrays: ``load`` a file into a :class:`Mesh`, validated and within limits.

``from renderer.mesh import load, Mesh, Material, MeshLimits``. No GL here (trimesh and scipy,
yes).
"""

from renderer.mesh._types import Material, Mesh, MeshLimits
from renderer.mesh.loader import DEFAULT_SMOOTHING_ANGLE, FORMAT_NAMES, load

__all__ = ["DEFAULT_SMOOTHING_ANGLE", "FORMAT_NAMES", "Material", "Mesh", "MeshLimits", "load"]
