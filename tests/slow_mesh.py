"""A mesh that is slow to draw on purpose: ``n`` nearly coincident squares in one plane.

Every square covers most of the image at the same depth, so with the depth test at ``<=`` each
one is shaded in full: the cost is n × pixels × samples, a few seconds on llvmpipe for 4,000
squares at 512² with MSAA 4, whatever the GPU cache or G-buffer holds. Each square is turned
a little from the last so no two faces are duplicates a loader could drop.
"""

import numpy as np


def squares(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """-> (positions (4n, 3) float32, faces (2n, 3) uint32), counter-clockwise towards +z."""
    angles = np.random.default_rng(seed).uniform(0.0, 0.05, n)
    corners = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float64)
    c, s = np.cos(angles), np.sin(angles)
    x = corners[None, :, 0] * c[:, None] - corners[None, :, 1] * s[:, None]
    y = corners[None, :, 0] * s[:, None] + corners[None, :, 1] * c[:, None]
    positions = np.stack([x, y, np.zeros_like(x)], axis=-1).reshape(-1, 3).astype(np.float32)
    base = 4 * np.arange(n, dtype=np.uint32)[:, None]
    two = np.array([0, 1, 2, 0, 2, 3], np.uint32)
    faces = (base + two).reshape(-1, 3)
    return positions, faces.astype(np.uint32)


def squares_obj(n: int, seed: int = 0) -> bytes:
    """The same squares as a Wavefront OBJ (y up, like the built-ins, so the default camera
    sees the squares face on)."""
    positions, faces = squares(n, seed)
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in positions.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces.tolist()]
    return ("\n".join(lines) + "\n").encode()


def squares_mesh(n: int, seed: int = 0):
    from renderer.mesh import Material, Mesh

    positions, faces = squares(n, seed)
    normals = np.tile(np.array([[0.0, 0.0, 1.0]], np.float32), (len(positions), 1))
    return Mesh(
        positions,
        normals,
        None,
        None,
        faces,
        np.zeros(len(faces), np.uint16),
        [Material("white", np.ones(4, np.float32), None)],
        name="squares",
        format="builtin",
    )
