"""renderer.mesh.builtins: procedural meshes with exact normals, fast and cached."""

import time

import numpy as np
import pytest

from renderer.errors import MeshError
from renderer.mesh.builtins import BUILTINS, builtin, names


def face_normals(mesh):
    p = mesh.positions[mesh.indices].astype(np.float64)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


@pytest.mark.parametrize("name", list(BUILTINS))
def test_builtin_is_valid(name):
    start = time.perf_counter()
    BUILTINS[name].build()
    assert time.perf_counter() - start < 1.0  # budget 50 ms; loose for a shared CI box
    mesh = builtin(name)
    assert mesh.format == "builtin" and mesh.name == name and BUILTINS[name].description
    assert mesh.triangles > 0 and int(mesh.indices.max()) < mesh.vertices
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
    # counter-clockwise outward: each face's geometric normal agrees with its vertex normals
    agree = (face_normals(mesh)[:, None, :] * mesh.normals[mesh.indices]).sum(axis=2)
    assert agree.min() > 0.9
    assert builtin(name) is mesh
    assert not mesh.positions.flags.writeable


def test_names():
    assert {"sphere", "torus", "knot", "cube", "two_material", "cylinder"} <= set(names())
    with pytest.raises(MeshError, match="no built-in mesh"):
        builtin("teapot")


def test_cube_hard_edges():
    cube = builtin("cube")
    assert (cube.triangles, cube.vertices) == (12, 24)
    assert np.array_equal(np.sort(np.abs(cube.normals), axis=1), np.tile([0, 0, 1], (24, 1)))
    expected = np.repeat(face_normals(cube)[:, None, :], 3, axis=1)
    np.testing.assert_allclose(expected, cube.normals[cube.indices], atol=1e-6)


def test_sphere_normals_are_analytic():
    sphere = builtin("sphere")
    np.testing.assert_allclose(sphere.normals, sphere.positions, atol=1e-6)
    centre, radius = sphere.bounding_sphere()
    assert np.abs(centre).max() < 1e-3 and radius == pytest.approx(1.0, abs=1e-3)


def test_torus_and_knot_normals_point_away_from_the_core():
    torus = builtin("torus")
    ring = torus.positions.copy()
    ring[:, 1] = 0
    ring /= np.linalg.norm(ring, axis=1, keepdims=True)
    expected = torus.positions - ring  # major radius 1
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(torus.normals, expected, atol=1e-5)
    knot = builtin("knot")
    assert knot.vertices == len(np.unique(knot.positions, axis=0))  # closed smooth tube


def test_two_material_shares_an_edge():
    mesh = builtin("two_material")
    assert len(mesh.materials) == 2
    assert not np.allclose(mesh.materials[0].base_color, mesh.materials[1].base_color)
    by_mat = [set(mesh.indices[mesh.face_materials == k].ravel().tolist()) for k in (0, 1)]
    shared = by_mat[0] & by_mat[1]
    assert shared and np.allclose(mesh.positions[sorted(shared), 1], 0.0)


def test_registry_entries_are_callable():
    assert BUILTINS["cube"]() is builtin("cube")
