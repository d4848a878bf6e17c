"""renderer.mesh: loading, validation, limits, stats and the npz cache."""

import base64
import io
import json
import struct
import time
import zipfile

import numpy as np
import pytest
import trimesh

from renderer.errors import LimitError, MeshError, UnsupportedFormatError
from renderer.mesh import Material, Mesh, MeshLimits, load
from renderer.ramp.color import srgb_to_linear

OK_FILES = [
    "BoxTextured.glb", "CesiumMilkTruck.glb", "Duck.glb", "cow.obj", "cube_with_vertexcolors.obj",
    "cubevc.glb", "fandisk.obj", "featuretype.STL", "monkey.glb", "multibody.stl",
    "quadknot.obj", "soup.stl", "suzanne.obj", "teapot.obj", "teapot.stl", "torus.STL",
]  # fmt: skip


def check_arrays(mesh: Mesh) -> None:
    n = mesh.vertices
    assert mesh.triangles > 0 and n > 0
    assert mesh.positions.dtype == np.float32 and mesh.positions.shape == (n, 3)
    assert mesh.indices.dtype == np.uint32 and int(mesh.indices.max()) < n
    assert mesh.face_materials.dtype == np.uint16
    assert int(mesh.face_materials.max()) < len(mesh.materials)
    for arr in (mesh.positions, mesh.normals, mesh.uv, mesh.colors):
        assert arr is None or np.isfinite(arr).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-4)
    lo, hi = np.array(mesh.stats()["bounds"])
    assert np.all(hi >= lo) and (hi - lo).max() > 0
    center, radius = mesh.bounding_sphere()
    assert np.linalg.norm(mesh.positions - center, axis=1).max() <= radius


# -- the corpus --------------------------------------------------------------------------------


@pytest.mark.parametrize("name", OK_FILES)
def test_corpus_ok_loads(corpus, name):
    mesh = load(corpus / "ok" / name)
    check_arrays(mesh)
    assert mesh.format == name.rsplit(".", 1)[1].lower()


def test_corpus_materials_textures_colours(corpus):
    truck = load(corpus / "ok" / "CesiumMilkTruck.glb")
    assert len(truck.materials) >= 4
    assert any(m.texture is not None for m in truck.materials) and truck.uv is not None
    duck = load(corpus / "ok" / "Duck.glb")
    assert duck.materials[0].texture is not None and duck.materials[0].texture.shape[2] == 4
    assert duck.uv is not None and duck.uv.shape == (duck.vertices, 2)
    cubevc = load(corpus / "ok" / "cubevc.glb")
    assert cubevc.colors is not None and cubevc.colors.shape == (cubevc.vertices, 4)
    objvc = load(corpus / "ok" / "cube_with_vertexcolors.obj")
    assert objvc.colors is not None and len(np.unique(objvc.colors, axis=0)) > 1


def test_corpus_wheels_are_instanced_with_transforms(corpus):
    truck = load(corpus / "ok" / "CesiumMilkTruck.glb")
    wheels = [i for i, m in enumerate(truck.materials) if m.name == "wheels"]
    assert len(wheels) == 1  # one material shared by both instances
    wheel_faces = truck.face_materials == wheels[0]
    x = truck.positions[truck.indices[wheel_faces].ravel(), 0]
    assert x.min() < -1.0 and x.max() > 1.0  # front and rear axle: both node transforms used


def test_lander_kd_is_the_base_colour(corpus):
    donut = load(corpus / "lander" / "Donut.obj")
    assert [m.name for m in donut.materials] == ["mat1"]
    expected = np.append(srgb_to_linear(np.array([0.7, 0.0, 0.7])), 1.0)
    np.testing.assert_allclose(donut.materials[0].base_color, expected, atol=1e-6)
    sphere = load(corpus / "lander" / "sphere.obj")
    np.testing.assert_allclose(sphere.materials[0].base_color[:3], srgb_to_linear([0, 0.7, 0]),
                               atol=1e-6)  # fmt: skip


def test_missing_mtl_is_a_warning(corpus):
    mesh = load(corpus / "ok" / "quadknot.obj")
    assert any("quadknot.obj.mtl" in w and "not found" in w for w in mesh.warnings)
    assert mesh.triangles == 2880  # 1440 quads


def test_fandisk_creases_stay_sharp(corpus):
    mesh = load(corpus / "ok" / "fandisk.obj")
    assert any("computed smooth normals" in w for w in mesh.warnings)
    # split at creases: more vertices than distinct positions, but far fewer than corners
    distinct = len(np.unique(mesh.positions, axis=0))
    assert distinct < mesh.vertices < 3 * mesh.triangles // 2
    # every vertex normal is within the crease angle of its face's normal
    p = mesh.positions[mesh.indices].astype(np.float64)
    fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    fn /= np.linalg.norm(fn, axis=1, keepdims=True)
    cos = (mesh.normals[mesh.indices] * fn[:, None]).sum(axis=2)
    assert cos.min() > np.cos(np.radians(45))


def test_multibody_winding_warning(corpus):
    mesh = load(corpus / "ok" / "multibody.stl")
    assert any("winding" in w for w in mesh.warnings)


BAD = [
    ("BoxWithInfinites.glb", MeshError, "not finite"),
    ("IndexOutOfRange.gltf", MeshError, "out of range"),
    ("malformed.obj", MeshError, "out of range"),
    ("OutOfMemory.off", MeshError, "header declares 353,535,235,358 vertices"),
    ("empty.ply", MeshError, "no triangles"),
    ("integer-out-of-bounds.gltf", MeshError, "byteLength"),
]


@pytest.mark.parametrize(("name", "error", "fragment"), BAD)
def test_corpus_bad_refused(corpus, name, error, fragment):
    with pytest.raises(error) as info:
        load(corpus / "bad" / name)
    assert fragment in info.value.message
    assert info.value.message.split(":")[0] in {"OBJ", "glTF", "GLB", "STL", "PLY", "OFF"}


def test_out_of_memory_off_is_refused_fast(corpus):
    start = time.perf_counter()
    with pytest.raises(MeshError):
        load((corpus / "bad" / "OutOfMemory.off").read_bytes(), "OutOfMemory.off")
    assert time.perf_counter() - start < 5  # generous: it is microseconds, never an allocation


def test_gltf_bytes_without_their_bin(corpus):
    data = (corpus / "bad" / "IndexOutOfRange.gltf").read_bytes()
    with pytest.raises(MeshError, match=r"IndexOutOfRange\.bin.*not found"):
        load(data, "IndexOutOfRange.gltf")


# -- hand-made files (always run) -----------------------------------------------------------

QUAD_OBJ = b"""v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
v 2 1 0
f 1 2 3 4
f 2 5 6 3
"""

MTL = b"newmtl red\nKd 0.5 0.0 0.0\nd 0.5\nnewmtl blue\nKd 0 0 1\n"
TWO_MTL_OBJ = b"""mtllib box.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
usemtl red
f 1 2 3
f 1 3 4
usemtl blue
f 1 2 5
"""


def test_quads_triangulated():
    mesh = load(QUAD_OBJ, "quads.obj")
    assert mesh.triangles == 4
    check_arrays(mesh)
    np.testing.assert_allclose(np.abs(mesh.normals[:, 2]), 1.0)  # flat: one smooth plane


def test_zip_with_obj_and_mtl():
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("model/box.obj", TWO_MTL_OBJ)
        zf.writestr("model/box.mtl", MTL)
        zf.writestr("__MACOSX/model/._box.obj", b"junk")
    mesh = load(buf.getvalue(), "upload.zip")
    names = [m.name for m in mesh.materials]
    assert sorted(names) == ["blue", "red"]
    red = mesh.materials[names.index("red")]
    np.testing.assert_allclose(red.base_color, [srgb_to_linear(0.5), 0, 0, 0.5], atol=1e-6)
    assert np.bincount(mesh.face_materials).tolist() in ([2, 1], [1, 2])
    assert not mesh.warnings or all("not found" not in w for w in mesh.warnings)


def test_zip_references_cannot_escape(tmp_path):
    secret = tmp_path / "secret.mtl"
    secret.write_bytes(b"newmtl red\nKd 1 0 0\n")
    obj = TWO_MTL_OBJ.replace(b"mtllib box.mtl", b"mtllib ../../secret_dir/../secret.mtl")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("box.obj", obj)
    mesh = load(buf.getvalue(), "up.zip")
    assert [m.name for m in mesh.materials] == ["default"]
    assert any("not found" in w for w in mesh.warnings)


def test_mapping_resolver_and_texture():
    from PIL import Image

    png = io.BytesIO()
    Image.new("RGB", (4, 2), (255, 0, 0)).save(png, "PNG")
    obj = (
        b"mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
        b"usemtl tex\nf 1/1 2/2 3/3\n"
    )
    files = {"t.mtl": b"newmtl tex\nKd 1 1 1\nmap_Kd tex.png\n", "tex.png": png.getvalue()}
    mesh = load(obj, "t.obj", resolver=files)
    assert mesh.materials[0].texture.shape == (2, 4, 4)
    assert mesh.materials[0].texture[0, 0].tolist() == [255, 0, 0, 255]
    assert mesh.uv is not None


def test_unknown_extension():
    with pytest.raises(UnsupportedFormatError, match=r"\.fbx"):
        load(b"whatever", "model.fbx")


@pytest.mark.parametrize("data", [b"", b"   \n"])
def test_empty_file(data):
    with pytest.raises(MeshError, match="empty"):
        load(data, "x.obj")


def test_point_cloud_refused():
    ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n" \
          b"property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n"  # fmt: skip
    with pytest.raises(MeshError, match="points"):
        load(ply, "cloud.ply")


def test_ply_huge_header_refused():
    ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 900000000000\nproperty float x\n" \
          b"property float y\nproperty float z\nend_header\n" + b"\0" * 36  # fmt: skip
    with pytest.raises(MeshError, match="header declares"):
        load(ply, "big.ply")


def test_line_only_gltf_refused():
    points = np.array([[0, 0, 0], [1, 0, 0]], dtype=np.float32).tobytes()
    doc = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 1}]}],
        "buffers": [{"byteLength": 24, "uri": "data:application/octet-stream;base64,"
                     + base64.b64encode(points).decode()}],
        "bufferViews": [{"buffer": 0, "byteLength": 24}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 0, 0]}],
    }  # fmt: skip
    with pytest.raises(MeshError, match="only lines"):
        load(json.dumps(doc).encode(), "lines.gltf")


def test_non_finite_and_bad_index_obj():
    with pytest.raises(MeshError, match="not finite"):
        load(b"v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n", "nan.obj")
    with pytest.raises(MeshError, match="out of range"):
        load(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "idx.obj")


def test_garbage_never_escapes_raw():
    for name in ["a.glb", "a.gltf", "a.stl", "a.ply", "a.off", "a.obj", "a.zip"]:
        with pytest.raises(MeshError):
            load(b"\x00\x01garbage\xff" * 10, name)


def test_degenerate_faces_removed_with_warning():
    obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 3\n"
    mesh = load(obj, "degen.obj")
    assert mesh.triangles == 1
    assert any("removed 2 degenerate" in w for w in mesh.warnings)
    with pytest.raises(MeshError, match="degenerate"):
        load(b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "line.obj")


def stl_bytes(mesh: trimesh.Trimesh) -> bytes:
    return trimesh.exchange.stl.export_stl(mesh)


def test_stl_box_gets_hard_edges():
    data = stl_bytes(trimesh.creation.box())
    mesh = load(data, "box.stl")
    assert mesh.triangles == 12 and mesh.vertices == 24  # welded, then split at the 90° edges
    assert np.allclose(np.abs(mesh.normals).max(axis=1), 1.0)


def test_stl_sphere_is_smooth():
    mesh = load(stl_bytes(trimesh.creation.icosphere(subdivisions=3)), "ball.stl")
    assert mesh.vertices == 642  # fully welded: smooth
    radial = mesh.positions / np.linalg.norm(mesh.positions, axis=1, keepdims=True)
    assert (mesh.normals * radial).sum(axis=1).min() > 0.99


def test_stl_truncated_binary():
    data = stl_bytes(trimesh.creation.box())
    with pytest.raises(MeshError, match="header declares 12 triangles"):
        load(data[:-60], "cut.stl")


def test_limits():
    data = stl_bytes(trimesh.creation.box())
    with pytest.raises(LimitError, match="over the limit"):
        load(data, "box.stl", limits=MeshLimits(max_triangles=10))
    with pytest.raises(LimitError, match="bytes"):
        load(data, "box.stl", limits=MeshLimits(max_bytes=100))
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("big.obj", b"#" * 200_000)
    with pytest.raises(LimitError, match="unpacks"):
        load(buf.getvalue(), "bomb.zip", limits=MeshLimits(max_bytes=100_000))


def test_gltf_export_round_trip_keeps_normals_and_colour():
    box = trimesh.creation.box()
    box.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.PBRMaterial(name="paint", baseColorFactor=[1.0, 0.5, 0, 1])
    )
    glb = trimesh.Scene(box).export(file_type="glb")
    mesh = load(glb, "box.glb")
    assert mesh.materials[0].name == "paint"
    np.testing.assert_allclose(mesh.materials[0].base_color, [1, 128 / 255, 0, 1], atol=1e-6)
    check_arrays(mesh)


def test_stats_hash_npz_round_trip(tmp_path):
    tex = np.random.default_rng(1).integers(0, 255, (3, 5, 4), dtype=np.uint8)
    mesh = Mesh(
        positions=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 2]],
        normals=[[0, 0, 1]] * 4,
        uv=[[0, 0], [1, 0], [0, 1], [1, 1]],
        colors=np.ones((4, 4)),
        indices=[[0, 1, 2], [0, 2, 3]],
        face_materials=[0, 1],
        materials=[Material("a", [1, 0, 0, 1], tex), Material("b", [0, 0, 1, 1])],
        name="t",
        format="obj",
        warnings=["hello"],
    )
    stats = mesh.stats()
    assert stats == {
        "triangles": 2, "vertices": 4, "bounds": [[0, 0, 0], [1, 1, 2]],
        "materials": ["a", "b"], "warnings": ["hello"],
    }  # fmt: skip
    path = tmp_path / "m.npz"
    mesh.save_npz(path)
    back = Mesh.load_npz(path)
    assert back.content_hash() == mesh.content_hash()
    for key in ("positions", "normals", "uv", "colors", "indices", "face_materials"):
        a, b = getattr(mesh, key), getattr(back, key)
        assert a.dtype == b.dtype and np.array_equal(a, b)
    assert np.array_equal(back.materials[0].texture, tex) and back.materials[1].texture is None
    assert (back.name, back.format, back.warnings) == ("t", "obj", ["hello"])
    assert mesh.nbytes == back.nbytes > tex.nbytes
    moved = Mesh.load_npz(path)
    moved.positions = moved.positions + 1
    moved.__post_init__()
    assert moved.content_hash() != mesh.content_hash()


def test_load_npz_rejects_garbage(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(MeshError, match="mesh cache"):
        Mesh.load_npz(bad)


def test_bounding_sphere_is_tight_and_contains():
    rng = np.random.default_rng(7)
    pts = rng.normal(size=(5000, 3))
    pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    mesh = Mesh(pts * 3 + [10, 0, 0], pts, None, None, [[0, 1, 2]], [0], [Material("m")])
    center, radius = mesh.bounding_sphere()
    assert center.dtype == np.float32
    assert np.linalg.norm(mesh.positions - center, axis=1).max() <= radius
    assert radius < 3.0 * 1.05


def test_mesh_constructor_validates():
    with pytest.raises(MeshError, match="out of range"):
        Mesh(np.zeros((3, 3)), np.zeros((3, 3)), None, None, [[0, 1, 5]], [0], [Material("m")])
    with pytest.raises(MeshError, match="shape"):
        Mesh(np.zeros((3, 2)), np.zeros((3, 3)), None, None, [[0, 1, 2]], [0], [Material("m")])


def test_binary_stl_count_header_over_limit():
    data = b"\0" * 80 + struct.pack("<I", 10) + b"\0" * 500
    with pytest.raises(LimitError):
        load(data, "x.stl", limits=MeshLimits(max_triangles=5))


def test_path_finds_mtl_beside_it_but_not_for_stored_uploads(tmp_path):
    (tmp_path / "box.obj").write_bytes(TWO_MTL_OBJ)
    (tmp_path / "box.mtl").write_bytes(MTL)
    assert sorted(m.name for m in load(tmp_path / "box.obj").materials) == ["blue", "red"]
    stored = tmp_path / "3fa2c0ffee"
    stored.write_bytes(TWO_MTL_OBJ)
    mesh = load(stored, "box.obj")
    assert [m.name for m in mesh.materials] == ["default"]
    assert any("box.mtl" in w and "not found" in w for w in mesh.warnings)


# -- face colours -------------------------------------------------------------------------------

# A unit square of two triangles sharing the diagonal (0,0)-(1,1): face 0 below it is red,
# face 1 above it is green.
TWO_FACE_PLY = b"""ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 2
property list uchar int vertex_indices
property uchar red
property uchar green
property uchar blue
end_header
0 0 0
1 0 0
1 1 0
0 1 0
3 0 1 2 255 0 0
3 0 2 3 0 255 0
"""
RED = np.array([1, 0, 0, 1], np.float32)
GREEN = np.array([0, 1, 0, 1], np.float32)


def _corner_colors_by_face(mesh):
    """{"below" / "above" the diagonal: (3, 4) colours of that face's corners}."""
    out = {}
    for face in mesh.indices:
        cx, cy, _ = mesh.positions[face].mean(axis=0)
        out["below" if cy < cx else "above"] = mesh.colors[face]
    assert sorted(out) == ["above", "below"]
    return out


def _assert_red_below_green_above(mesh):
    assert mesh.triangles == 2
    assert mesh.vertices == 6  # the two diagonal vertices split, one copy per colour
    corners = _corner_colors_by_face(mesh)
    assert np.array_equal(corners["below"], np.tile(RED, (3, 1)))
    assert np.array_equal(corners["above"], np.tile(GREEN, (3, 1)))


def test_ply_face_colours_land_on_every_corner_of_their_face():
    mesh = load(TWO_FACE_PLY, "two.ply")
    assert mesh.colors.dtype == np.float32
    _assert_red_below_green_above(mesh)
    # the split copies of a shared vertex keep one position and one normal
    for corner in ([0, 0, 0], [1, 1, 0]):
        at = (mesh.positions == corner).all(axis=1)
        assert at.sum() == 2
        assert np.array_equal(mesh.normals[at][0], mesh.normals[at][1])


def test_ply_face_colours_with_file_normals_and_quads():
    ply = (
        TWO_FACE_PLY.replace(b"property float z\n", b"property float z\nproperty float nx\n"
                             b"property float ny\nproperty float nz\n")
        .replace(b"element face 2", b"element face 1")
        .replace(b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n", b"0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n"
                 b"0 1 0 0 0 1\n")
        .replace(b"3 0 1 2 255 0 0\n3 0 2 3 0 255 0\n", b"4 0 1 2 3 255 128 0\n")
    )  # fmt: skip
    mesh = load(ply, "quad.ply")
    assert mesh.triangles == 2 and not any("computed" in w for w in mesh.warnings)
    want = np.append(srgb_to_linear(np.array([1.0, 128 / 255, 0.0])), 1).astype(np.float32)
    assert np.array_equal(mesh.colors[mesh.indices].reshape(-1, 4), np.tile(want, (6, 1)))
    assert np.array_equal(mesh.normals, np.tile([0, 0, 1], (mesh.vertices, 1)).astype(np.float32))


def _polygon_ply(encoding: str, polygons) -> bytes:
    """A PLY of five vertices in the z = 0 plane and ``polygons`` [(indices, (r, g, b)), ...]."""
    verts = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0.5, 0)]
    head = (
        f"ply\nformat {encoding} 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
        f"property float z\nelement face {len(polygons)}\nproperty list uchar int "
        "vertex_indices\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
        "end_header\n"
    ).encode()
    if encoding == "ascii":
        rows = [" ".join(map(str, v)) for v in verts]
        rows += [" ".join(map(str, [len(f), *f, *c])) for f, c in polygons]
        return head + ("\n".join(rows) + "\n").encode()
    body = b"".join(struct.pack("<3f", *v) for v in verts)
    body += b"".join(struct.pack(f"<B{len(f)}i3B", len(f), *f, *c) for f, c in polygons)
    return head + body


@pytest.mark.parametrize(
    ("encoding", "polygons"),
    [
        ("ascii", [((0, 1, 2, 3), (0, 0, 255)), ((1, 4, 2), (255, 0, 0))]),  # quad + triangle
        # binary, quads only (the second repeats a corner: one of its triangles has no area)
        ("binary_little_endian", [((0, 1, 2, 3), (0, 0, 255)), ((1, 4, 4, 2), (255, 0, 0))]),
    ],
)
def test_ply_polygon_colours_reach_every_triangle_of_the_polygon(encoding, polygons):
    # trimesh keeps one colour per polygon but splits the quad into two triangles
    mesh = load(_polygon_ply(encoding, polygons), "polygons.ply")
    assert mesh.triangles >= 3
    for face in mesh.indices:
        in_quad = mesh.positions[face][:, 0].max() <= 1
        want = np.float32([0, 0, 1, 1] if in_quad else [1, 0, 0, 1])
        assert np.array_equal(mesh.colors[face], np.tile(want, (3, 1)))


def test_off_face_colours_land_on_every_corner_of_their_face():
    ints = b"OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 255 0 0\n3 0 2 3 0 255 0 255\n"
    floats = ints.replace(b"255 0 0\n", b"1.0 0.0 0.0\n").replace(b"0 255 0 255", b"0 1.0 0 1")
    for data in (ints, floats):
        _assert_red_below_green_above(load(data, "two.off"))


def test_off_face_colours_on_polygons_and_uncoloured_faces():
    # a quad (triangulated by trimesh into two triangles) in blue, a plain triangle beside it
    data = b"OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n4 0 1 2 3 0 0 255\n3 1 4 2\n"
    mesh = load(data, "poly.off")
    assert mesh.triangles == 3
    for face in mesh.indices:
        inside_quad = mesh.positions[face][:, 0].max() <= 1
        want = [0, 0, 1, 1] if inside_quad else [1, 1, 1, 1]  # no colour: white, no tint
        assert np.array_equal(mesh.colors[face], np.tile(np.float32(want), (3, 1)))
    # a colormap index (one integer) needs a colormap OFF doesn't carry: no colours at all
    indexed = data.replace(b" 0 0 255\n", b" 7\n")
    assert load(indexed, "poly.off").colors is None


def test_obj_face_colours_are_per_face_materials():
    # OBJ has no per-face colour: a face's colour is its material's Kd (trimesh keeps those)
    obj = b"mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    obj += b"usemtl red\nf 1 2 3\nusemtl green\nf 1 3 4\n"
    mtl = b"newmtl red\nKd 1 0 0\nnewmtl green\nKd 0 1 0\n"
    mesh = load(obj, "two.obj", resolver={"two.mtl": mtl})
    assert mesh.colors is None and mesh.triangles == 2
    for face, material in zip(mesh.indices, mesh.face_materials, strict=True):
        cx, cy, _ = mesh.positions[face].mean(axis=0)
        want = RED if cy < cx else GREEN
        assert np.array_equal(mesh.materials[material].base_color, want)


# -- hostile-input bounds (issue 8): counts before trimesh, textures once ----------------------


MIXED_POLYGONS = [(0, 1, 2), (0, 1, 2, 3), (0, 1, 4, 2, 3), (1, 4, 2, 3, 0, 1)]  # 1+2+3+4 = 10


def _mixed_polygon_file(name: str) -> tuple[bytes, list]:
    """A file of MIXED_POLYGONS over five vertices (OFF: the first two; trimesh can't
    triangulate an OFF polygon of more than four corners)."""
    polygons = MIXED_POLYGONS[:2] if name.endswith(".off") else MIXED_POLYGONS
    verts = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0.5 0\n"
    faces = [f"{len(f)} {' '.join(map(str, f))}" for f in polygons]
    if name.endswith(".ply"):
        head = (
            "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {len(polygons)}\n"
            "property list uchar int vertex_indices\nend_header\n"
        )
        text = head + verts + "".join(f"{f}\n" for f in faces)
    elif name.endswith(".off"):
        text = f"OFF\n# a comment line\n5 {len(polygons)} 0\n\n" + verts
        text += "".join(f"  {f} # trailing\n" for f in faces)
    else:
        text = "".join(f"v {v}\n" for v in verts.splitlines())
        text += "".join("f " + " ".join(f"{i + 1}//1" for i in f) + "\n" for f in polygons)
    return text.encode(), polygons


@pytest.mark.parametrize("name", ["mixed.ply", "mixed.off", "mixed.obj"])
def test_polygon_fan_out_is_counted_exactly_before_parsing(name):
    data, polygons = _mixed_polygon_file(name)
    triangles = sum(len(f) - 2 for f in polygons)
    assert load(data, name, limits=MeshLimits(max_triangles=triangles)).triangles <= triangles
    with pytest.raises(LimitError) as info:
        load(data, name, limits=MeshLimits(max_triangles=triangles - 1))
    assert f"{name}: its {len(polygons)} faces fan out to {triangles} triangles" in str(info.value)


def test_off_polygon_trimesh_cannot_read_is_named():
    data = b"OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0.5 0\n3 0 1 2\n5 0 1 4 2 3\n"
    with pytest.raises(MeshError, match=r"p\.off: face 1 \(line 9\) has 5 corners: an OFF"):
        load(data, "p.off")


@pytest.mark.parametrize("name", ["suzanne.obj", "quadknot.obj", "teapot.obj"])
def test_polygon_fan_out_of_real_files_matches_trimesh(corpus, name):
    data = (corpus / "ok" / name).read_bytes()
    faces = len(trimesh.load(io.BytesIO(data), file_type="obj", process=False, force="mesh").faces)
    load(data, name, limits=MeshLimits(max_triangles=faces))  # exactly at the limit: fine
    with pytest.raises(LimitError, match=f"fan out to {faces:,} triangles"):
        load(data, name, limits=MeshLimits(max_triangles=faces - 1))


def test_binary_ply_fan_out_from_its_first_face():
    # trimesh sizes every list of a binary element by its first row: 3 pentagons, 9 triangles
    verts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]], "<f4")
    head = (
        b"ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\n"
        b"property float y\nproperty float z\nelement face 3\n"
        b"property list uchar int vertex_indices\nend_header\n"
    )
    row = struct.pack("<B5i", 5, 0, 1, 4, 2, 3)
    data = head + verts.tobytes() + row * 3
    assert load(data, "p.ply", limits=MeshLimits(max_triangles=9)).triangles == 9
    with pytest.raises(LimitError, match=r"its 3 faces fan out to 9 triangles"):
        load(data, "p.ply", limits=MeshLimits(max_triangles=8))


def _gltf_triangle(**extra) -> dict:
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    b64 = base64.b64encode(pos).decode()
    return {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": 36, "uri": f"data:application/octet-stream;base64,{b64}"}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        **extra,
    }


def test_gltf_counts_checked_from_the_json():
    doc = _gltf_triangle()
    assert load(json.dumps(doc).encode(), "t.gltf").triangles == 1
    doc["accessors"].append({"componentType": 5126, "count": 1000, "type": "MAT4"})
    with pytest.raises(LimitError, match=r"accessor 1 declares 1,000 MAT4 float elements"):
        load(json.dumps(doc).encode(), "t.gltf", limits=MeshLimits(max_accessor_bytes=60_000))
    with pytest.raises(LimitError, match=r"accessor 0 \(POSITION of mesh 0 primitive 0\) has 3"):
        load(json.dumps(_gltf_triangle()).encode(), "t.gltf", limits=MeshLimits(max_vertices=2))
    dataless = _gltf_triangle()
    del dataless["accessors"][0]["bufferView"]
    with pytest.raises(MeshError, match=r"accessor 0 \(POSITION of mesh 0 primitive 0\) has no"):
        load(json.dumps(dataless).encode(), "t.gltf")


def test_gltf_instances_are_counted_as_trimesh_expands_them():
    from tests.hostile_meshes import instanced_nodes

    name, data = instanced_nodes(nodes=4, triangles=50)  # one 50-triangle grid, 4 nodes
    assert load(data, name, limits=MeshLimits(max_triangles=200)).triangles == 200
    with pytest.raises(LimitError, match=r"4 instances .* 200 triangles in all \(mesh 0, 50 "):
        load(data, name, limits=MeshLimits(max_triangles=199))
    # a child under two parents (not valid glTF) counts under each: trimesh walks each edge
    doc = _gltf_triangle(
        nodes=[{"children": [2]}, {"children": [2]}, {"mesh": 0}], scenes=[{"nodes": [0, 1]}]
    )
    with pytest.raises(LimitError, match=r"2 instances of its meshes, 2 triangles"):
        load(json.dumps(doc).encode(), "t.gltf", limits=MeshLimits(max_triangles=1))


def test_gltf_sparse_indices_are_bounded_by_their_accessor():
    from tests.hostile_meshes import sparse_index_past_count

    name, data = sparse_index_past_count(index=2)  # in range: fine
    assert load(data, name).triangles == 1
    name, data = sparse_index_past_count(index=3)
    with pytest.raises(MeshError, match=r"accessor 0: sparse index 0 is 3, but the accessor has 3"):
        load(data, name)


def test_gltf_compression_is_named():
    from tests.hostile_meshes import draco

    name, data = draco()
    with pytest.raises(MeshError, match=r"draco\.glb: mesh 0 primitive 0 uses Draco compression"):
        load(data, name)
    doc = _gltf_triangle(extensionsRequired=["EXT_meshopt_compression"])
    with pytest.raises(MeshError, match=r"re-export without meshopt compression"):
        load(json.dumps(doc).encode(), "t.gltf")


def test_gltf_node_cycle_is_named():
    doc = _gltf_triangle(nodes=[{"children": [1]}, {"mesh": 0, "children": [1]}])
    with pytest.raises(MeshError, match=r"t\.gltf: node 1 is its own ancestor \(nodes 1 → 1\)"):
        load(json.dumps(doc).encode(), "t.gltf")


def _textured_glb(materials: int, image: bytes) -> bytes:
    from tests.hostile_meshes import glb

    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    uv = np.array([[0, 0], [1, 0], [0, 1]], np.float32).tobytes()
    blob = pos + uv + image
    doc = {
        "asset": {"version": "2.0"},
        "bufferViews": [
            {"buffer": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 24},
            {"buffer": 0, "byteOffset": 60, "byteLength": len(image)},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
        ],
        "images": [{"bufferView": 2, "mimeType": "image/png"}],
        "textures": [{"source": 0}],
        "materials": [
            {"name": f"m{i}", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}
            for i in range(materials)
        ],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": i}]}
            for i in range(materials)
        ],
        "nodes": [{"mesh": i} for i in range(materials)],
        "scenes": [{"nodes": list(range(materials))}],
    }
    return glb(doc, blob)


def _image(size: tuple[int, int], fmt: str = "PNG") -> bytes:
    from PIL import Image

    out = io.BytesIO()
    grid = np.indices((size[1], size[0])).sum(axis=0) % 256
    Image.fromarray(np.stack([grid] * 3, axis=2).astype(np.uint8), "RGB").save(out, fmt)
    return out.getvalue()


def test_shared_texture_decoded_once_and_stored_once(tmp_path):
    mesh = load(_textured_glb(5, _image((64, 32))), "five.glb")
    assert len(mesh.materials) == 5 and len(mesh.textures()) == 1
    assert all(m.texture is mesh.materials[0].texture for m in mesh.materials)
    assert mesh.nbytes == sum(a.nbytes for a in mesh._arrays().values()) + 64 * 32 * 4
    path = tmp_path / "five.npz"
    mesh.save_npz(path)
    with np.load(path) as data:
        assert [k for k in data.files if k.startswith("texture_")] == ["texture_0"]
        assert data["material_textures"].tolist() == [0] * 5
    back = Mesh.load_npz(path)
    assert all(m.texture is back.materials[0].texture for m in back.materials)
    assert np.array_equal(back.materials[3].texture, mesh.materials[3].texture)
    assert back.content_hash() == mesh.content_hash()


def test_version_1_npz_still_loads(tmp_path):
    mesh = load(_textured_glb(2, _image((8, 8))), "two.glb")
    meta = {"version": 1, "name": mesh.name, "format": mesh.format, "warnings": [],
            "materials": [m.name for m in mesh.materials]}  # fmt: skip
    path = tmp_path / "v1.npz"
    np.savez(
        path,
        **mesh._arrays(),
        material_colors=np.stack([m.base_color for m in mesh.materials]),
        texture_0=mesh.materials[0].texture,
        meta=np.frombuffer(json.dumps(meta).encode(), np.uint8),
    )
    back = Mesh.load_npz(path)
    assert np.array_equal(back.materials[0].texture, mesh.materials[0].texture)
    assert back.materials[1].texture is None


def test_texture_decoded_like_pillow_does(corpus):
    from PIL import Image

    mesh = load(corpus / "ok" / "Duck.glb")
    raw = trimesh.load(corpus / "ok" / "Duck.glb", process=False, force="scene")
    geom = next(iter(raw.geometry.values()))
    want = np.asarray(geom.visual.material.baseColorTexture.convert("RGBA"))
    assert isinstance(geom.visual.material.baseColorTexture, Image.Image)
    assert np.array_equal(mesh.materials[0].texture, want)


def test_texture_size_checked_from_the_header():
    # 300×200 is 60,000 pixels: over a 50,000-pixel budget, refused before decoding
    with pytest.raises(LimitError, match=r"material 'm0' is 300×200 \(60,000 pixels\)"):
        load(_textured_glb(1, _image((300, 200))), "t.glb",
             limits=MeshLimits(max_texture_pixels=50_000))  # fmt: skip
    # a JPEG decodes reduced (draft) when scaling down: 1/4 of 800×400 fits the budget
    mesh = load(_textured_glb(1, _image((800, 400), "JPEG")), "t.glb",
                limits=MeshLimits(max_texture_size=200, max_texture_pixels=50_000))  # fmt: skip
    assert mesh.materials[0].texture.shape == (100, 200, 4)
    assert any("was 800px: scaled down to 200px" in w for w in mesh.warnings)
    # what all of a mesh's distinct textures may keep
    with pytest.raises(LimitError, match=r"over the limit of 10,000 bytes for one mesh"):
        load(_textured_glb(1, _image((64, 64))), "t.glb",
             limits=MeshLimits(max_texture_bytes=10_000))  # fmt: skip


def test_referenced_file_read_once_however_often_named():
    calls = []

    def texture(cap):
        calls.append(cap)
        return _image((4, 4))

    obj = b"mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
    obj += b"".join(b"usemtl m%d\nf 1/1 2/2 3/3\n" % i for i in range(3))
    mtl = b"".join(b"newmtl m%d\nKd 1 1 1\nmap_Kd tex.png\n" % i for i in range(3))
    mesh = load(obj, "t.obj", resolver={"t.mtl": mtl, "tex.png": texture})
    assert len(calls) == 1 and calls[0] < MeshLimits().max_bytes
    assert len(mesh.textures()) == 1


def test_trimesh_errors_never_reach_the_message():
    # an unreadable number: trimesh's "could not be read to its end due to unmatched data"
    with pytest.raises(MeshError) as info:
        load(b"v a b c\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "words.obj")
    assert info.value.message == "OBJ: could not read words.obj as OBJ"
    assert isinstance(info.value.__cause__, Exception)  # the library's error, for logs
