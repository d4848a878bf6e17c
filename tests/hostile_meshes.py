"""Small hostile mesh uploads, built in memory: each is a few bytes to a megabyte that a naive
loader turns into gigabytes, a hang or a leaked traceback (issue 8, items 2, 5 and 7).

Every builder returns ``(filename, bytes)``. Nothing here is written to the repository; tests
and the hostile-input script build the files when they run.
"""

from __future__ import annotations

import functools
import io
import json
import struct
import zipfile
import zlib

import numpy as np

MiB = 1024 * 1024
FLOAT, UINT = 5126, 5125


def glb(doc: dict, blob: bytes = b"") -> bytes:
    """A GLB container around ``doc`` (its buffer 0 is ``blob``)."""
    if blob:
        doc = {**doc, "buffers": [{"byteLength": len(blob)}]}
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\0" * (-len(blob) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text
    if blob:
        chunks += struct.pack("<I4s", len(blob), b"BIN\0") + blob
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


@functools.lru_cache(maxsize=8)
def png(width: int, height: int, mode: str = "RGB") -> bytes:
    """A one-colour PNG written by hand (Pillow would allocate the whole image to write it):
    every row is filter 1 (Sub) with zero deltas, so 13376² deflates to well under a MB."""
    channels = {"L": 1, "RGB": 3, "RGBA": 4}[mode]
    colour = {"L": 0, "RGB": 2, "RGBA": 6}[mode]
    first = b"\x01" + bytes([200] * channels) + bytes(channels * (width - 1))
    rest = b"\x01" + bytes(channels * width)
    z = zlib.compressobj(9)
    body = z.compress(first)
    for _ in range(height - 1):
        body += z.compress(rest)
    body += z.flush()

    def chunk(kind: bytes, payload: bytes) -> bytes:
        crc = zlib.crc32(kind + payload) & 0xFFFFFFFF
        return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", crc)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, colour, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", body) + chunk(b"IEND", b"")


def _triangle_blob(with_uv: bool = True) -> tuple[bytes, list[dict], list[dict]]:
    """One triangle: positions, uv, indices as accessors 0, 1, 2 over views 0, 1, 2."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    uv = np.array([[0, 0], [1, 0], [0, 1]], np.float32).tobytes()
    idx = np.array([0, 1, 2], np.uint32).tobytes()
    parts = [pos, uv, idx] if with_uv else [pos, idx]
    views, offset = [], 0
    for p in parts:
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(p)})
        offset += len(p)
    acc = [
        {
            "bufferView": 0,
            "componentType": FLOAT,
            "count": 3,
            "type": "VEC3",
            "min": [0, 0, 0],
            "max": [1, 1, 0],
        }
    ]
    if with_uv:
        acc.append({"bufferView": 1, "componentType": FLOAT, "count": 3, "type": "VEC2"})
    acc.append({"bufferView": len(parts) - 1, "componentType": UINT, "count": 3, "type": "SCALAR"})
    return b"".join(parts), views, acc


def _scene(meshes: list[dict], **extra) -> dict:
    nodes = [{"mesh": i} for i in range(len(meshes))]
    return {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "meshes": meshes,
        **extra,
    }


def dataless_accessor(count: int = 180_000_000) -> tuple[str, bytes]:
    """~500 bytes: POSITION has no bufferView (zero-filled by spec) and ``count`` 180M."""
    blob, views, acc = _triangle_blob(with_uv=False)
    acc[0] = {"componentType": FLOAT, "count": count, "type": "VEC3"}
    doc = _scene(
        [{"primitives": [{"attributes": {"POSITION": 0}}]}], accessors=acc, bufferViews=views
    )
    return "dataless.glb", glb(doc, blob)


def sparse_accessor(count: int = 180_000_000) -> tuple[str, bytes]:
    """A sparse POSITION accessor: a few replaced values over a zero base of ``count``."""
    blob, views, acc = _triangle_blob(with_uv=False)
    acc[0] = {
        "componentType": FLOAT,
        "count": count,
        "type": "VEC3",
        "sparse": {
            "count": 3,
            "indices": {"bufferView": 1, "componentType": UINT},
            "values": {"bufferView": 0},
        },
    }
    doc = _scene(
        [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        accessors=acc,
        bufferViews=views,
    )
    return "sparse.glb", glb(doc, blob)


def dataless_indices(count: int = 300_000_000) -> tuple[str, bytes]:
    """Three real vertices, an index accessor without data claiming 300M indices."""
    blob, views, acc = _triangle_blob(with_uv=False)
    acc[1] = {"componentType": UINT, "count": count, "type": "SCALAR"}
    doc = _scene(
        [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        accessors=acc,
        bufferViews=views,
    )
    return "indices.glb", glb(doc, blob)


def shared_texture(materials: int = 40, size: int = 4096) -> tuple[str, bytes]:
    """~85 KB: ``materials`` materials (one triangle each) sharing one size² PNG."""
    blob, views, acc = _triangle_blob()
    image = png(size, size)
    views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(image)})
    meshes = [
        {
            "primitives": [
                {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": i}
            ]
        }
        for i in range(materials)
    ]
    mats = [
        {"name": f"m{i}", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}
        for i in range(materials)
    ]
    doc = _scene(
        meshes,
        accessors=acc,
        bufferViews=views,
        materials=mats,
        textures=[{"source": 0}],
        images=[{"bufferView": len(views) - 1, "mimeType": "image/png"}],
    )
    return "shared-texture.glb", glb(doc, blob + image)


def huge_texture(size: int = 13376) -> tuple[str, bytes]:
    """~700 KB: one triangle whose texture is a size² PNG."""
    _, data = shared_texture(materials=1, size=size)
    return "huge-texture.glb", data


def cyclic_nodes() -> tuple[str, bytes]:
    """Node 0 → 1 → 2 → 0, the mesh on node 1: trimesh's parent walk ends in 'Iteration limit
    exceeded' (a ValueError out of the scene graph: a 500 before the fix)."""
    blob, views, acc = _triangle_blob(with_uv=False)
    doc = _scene(
        [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        accessors=acc,
        bufferViews=views,
    )
    doc["nodes"] = [{"children": [1]}, {"mesh": 0, "children": [2]}, {"children": [0]}]
    doc["scenes"] = [{"nodes": [0]}]
    return "cyclic.glb", glb(doc, blob)


def zip_bomb(
    inflated: int = 1024 * MiB, declared: int = 4096, references: int = 3
) -> tuple[str, bytes]:
    """~1 MB zip: an OBJ + MTL whose ``references`` materials all ``map_Kd`` one member
    (tex.png) that inflates to ``inflated`` bytes while its headers say ``declared``."""
    obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
    for i in range(references):
        obj += f"usemtl m{i}\nf 1/1 2/2 3/3\n"
    mtl = "".join(f"newmtl m{i}\nKd 1 1 1\nmap_Kd tex.png\n" for i in range(references))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("model.obj", obj)
        z.writestr("m.mtl", mtl)
        z.writestr("tex.png", b"")  # a placeholder, replaced below
    raw = out.getvalue()
    stream, crc = _zeros(inflated)
    return "bomb.zip", _replace_member(raw, "tex.png", stream, crc, declared)


@functools.lru_cache(maxsize=2)
def _zeros(inflated: int) -> tuple[bytes, int]:
    """(a raw deflate stream of ``inflated`` zero bytes, their CRC-32): built once a run."""
    comp = zlib.compressobj(9, zlib.DEFLATED, -15)
    zeros = bytes(MiB)
    stream = b"".join(comp.compress(zeros) for _ in range(inflated // MiB)) + comp.flush()
    crc = 0
    for _ in range(inflated // MiB):
        crc = zlib.crc32(zeros, crc)
    return stream, crc


def _replace_member(raw: bytes, name: str, stream: bytes, crc: int, declared: int) -> bytes:
    """Rewrite the zip ``raw`` with member ``name``'s data replaced by the deflate ``stream``
    and both of its headers claiming ``declared`` uncompressed bytes."""
    archive = zipfile.ZipFile(io.BytesIO(raw))
    out = io.BytesIO()
    central = []
    for info in archive.infolist():
        data = raw[info.header_offset :]
        fname_len, extra_len = struct.unpack_from("<HH", data, 26)
        start = 30 + fname_len + extra_len
        body = stream if info.filename == name else data[start : start + info.compress_size]
        size = declared if info.filename == name else info.file_size
        c = crc if info.filename == name else info.CRC
        offset = out.tell()
        fname = info.filename.encode()
        out.write(
            struct.pack(
                "<IHHHHHIIIHH", 0x04034B50, 20, 0, 8, 0, 0, c, len(body), size, len(fname), 0
            )
            + fname
            + body
        )
        central.append(
            struct.pack(
                "<IHHHHHHIIIHHHHHII",
                0x02014B50,
                20,
                20,
                0,
                8,
                0,
                0,
                c,
                len(body),
                size,
                len(fname),
                0,
                0,
                0,
                0,
                0,
                offset,
            )
            + fname
        )
    cd_offset = out.tell()
    cd = b"".join(central)
    out.write(cd)
    out.write(
        struct.pack(
            "<IHHHHIIH", 0x06054B50, 0, 0, len(central), len(central), len(cd), cd_offset, 0
        )
    )
    return out.getvalue()


def polygon_ply(sides: int = 255, faces: int = 20_000, binary: bool = True) -> tuple[str, bytes]:
    """``faces`` faces of ``sides`` corners: each fans to sides − 2 triangles (20k × 253 =
    5.06M, just over the default limit) from 5 MB (binary, uchar indices) or 10 MB (ASCII,
    one-digit indices over 10 vertices)."""
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    verts = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1).astype(np.float32)
    fmt = "binary_little_endian" if binary else "ascii"
    head = (
        f"ply\nformat {fmt} 1.0\nelement vertex {len(verts)}\nproperty float x\n"
        f"property float y\nproperty float z\nelement face {faces}\n"
        "property list uchar uchar vertex_indices\nend_header\n"
    ).encode()
    if binary:
        row = struct.pack("<B", sides) + (np.arange(sides) % 10).astype(np.uint8).tobytes()
        return "polygons.ply", head + verts.tobytes() + row * faces
    return "polygons-ascii.ply", head + _vertex_lines(verts) + _face_line(sides, 0) * faces


def _vertex_lines(verts: np.ndarray, prefix: str = "") -> bytes:
    return "".join(f"{prefix}{x:g} {y:g} {z:g}\n" for x, y, z in verts).encode()


def _face_line(sides: int, base: int, prefix: str = "") -> bytes:
    """ "k i1 ... ik" (or "f i1 ... ik" with ``prefix``) over vertices base..base+9."""
    indices = " ".join(str(base + i % 10) for i in range(sides))
    return (f"{prefix} {indices}\n" if prefix else f"{sides} {indices}\n").encode()


def polygon_off(sides: int = 255, faces: int = 20_000) -> tuple[str, bytes]:
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    verts = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1)
    return "polygons.off", (
        f"OFF\n10 {faces} 0\n".encode() + _vertex_lines(verts) + _face_line(sides, 0) * faces
    )


def polygon_obj(sides: int = 255, faces: int = 20_000) -> tuple[str, bytes]:
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    verts = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1)
    return "polygons.obj", _vertex_lines(verts, "v ") + _face_line(sides, 1, "f") * faces


def ramp_png(size: int = 4096) -> tuple[str, bytes]:
    """~65 KB: a size² one-colour PNG for ramp import (a strip needs one row)."""
    return "ramp.png", png(size, size, "RGBA")


def sparse_index_past_count(index: int = 1_000_000_000) -> tuple[str, bytes]:
    """A 3-element POSITION accessor whose one sparse index is ``index`` (past its count)."""
    blob, views, acc = _triangle_blob(with_uv=False)
    at = len(blob)
    blob += np.array([index], np.uint32).tobytes() + np.array([5, 5, 5], np.float32).tobytes()
    views += [
        {"buffer": 0, "byteOffset": at, "byteLength": 4},
        {"buffer": 0, "byteOffset": at + 4, "byteLength": 12},
    ]
    acc[0]["sparse"] = {
        "count": 1,
        "indices": {"bufferView": 2, "componentType": UINT},
        "values": {"bufferView": 3},
    }
    doc = _scene(
        [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        accessors=acc,
        bufferViews=views,
    )
    return "sparse-index.glb", glb(doc, blob)


def draco() -> tuple[str, bytes]:
    """A Draco-compressed primitive (KHR_draco_mesh_compression): accessors without data, the
    geometry in a compressed buffer view (here just bytes: it is refused by name first)."""
    blob, views, acc = _triangle_blob(with_uv=False)
    for a in acc:
        a.pop("bufferView")
    ext = {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}
    prim = {"attributes": {"POSITION": 0}, "indices": 1, "extensions": ext}
    doc = _scene(
        [{"primitives": [prim]}],
        accessors=acc,
        bufferViews=views,
        extensionsUsed=["KHR_draco_mesh_compression"],
        extensionsRequired=["KHR_draco_mesh_compression"],
    )
    return "draco.glb", glb(doc, blob)


def instanced_nodes(nodes: int = 1600, triangles: int = 3000) -> tuple[str, bytes]:
    """~140 KB: one ``triangles``-triangle grid drawn by ``nodes`` nodes side by side (the
    audit's 238 KB GLB: 1,600 × 3,000 = 4.8M triangles drawn from a 3,000-triangle mesh)."""
    n = int(np.ceil(np.sqrt(triangles / 2))) + 1
    grid = np.stack(np.meshgrid(np.arange(n), np.arange(n)), -1).reshape(-1, 2)
    pos = np.column_stack([grid, np.zeros(len(grid))]).astype(np.float32)
    q = (np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None, :]).ravel()
    tris = np.concatenate([np.stack([q, q + 1, q + n], 1), np.stack([q + 1, q + n + 1, q + n], 1)])
    idx = tris[:triangles].astype(np.uint32)
    views = [
        {"buffer": 0, "byteLength": pos.nbytes},
        {"buffer": 0, "byteOffset": pos.nbytes, "byteLength": idx.nbytes},
    ]
    acc = [
        {
            "bufferView": 0,
            "componentType": FLOAT,
            "count": len(pos),
            "type": "VEC3",
            "min": pos.min(0).tolist(),
            "max": pos.max(0).tolist(),
        },
        {"bufferView": 1, "componentType": UINT, "count": idx.size, "type": "SCALAR"},
    ]
    side = int(np.ceil(np.sqrt(nodes)))
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": list(range(nodes))}],
        "nodes": [
            {"mesh": 0, "translation": [float(i % side * n), float(i // side * n), 0.0]}
            for i in range(nodes)
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": acc,
        "bufferViews": views,
    }
    return "instanced.glb", glb(doc, pos.tobytes() + idx.tobytes())


def many_faces_obj(faces: int = 1_250_000) -> tuple[str, bytes]:
    """~10 MB: ``faces`` triangles over three vertices: more than one render can draw (the
    audit's 52 MB OBJ of 4.85M faces was accepted and then never rendered in time)."""
    return "many.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + b"f 1 2 3\n" * faces


ATTACKS = {
    "dataless-accessor": dataless_accessor,
    "sparse-accessor": sparse_accessor,
    "dataless-indices": dataless_indices,
    "shared-texture": shared_texture,
    "huge-texture": huge_texture,
    "zip-bomb": zip_bomb,
    "zip-bomb-60mb-header": lambda: zip_bomb(declared=60 * MiB),
    "polygon-ply": polygon_ply,
    "polygon-ply-ascii": lambda: polygon_ply(binary=False),
    "polygon-off": polygon_off,
    "polygon-obj": polygon_obj,
    "cyclic-nodes": cyclic_nodes,
    "sparse-index": sparse_index_past_count,
    "draco": draco,
    "instanced-nodes": instanced_nodes,
    "many-faces-obj": many_faces_obj,
}


def _gltf_variant(change) -> bytes:
    """The one-triangle GLB with ``change(doc)`` applied to its JSON."""
    blob, views, acc = _triangle_blob()
    doc = _scene(
        [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2}]}],
        accessors=acc,
        bufferViews=views,
    )
    change(doc)
    return glb(doc, blob)


def _prim(doc: dict) -> dict:
    return doc["meshes"][0]["primitives"][0]


_PLY_HEAD = (
    b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    b"0 0 0\n1 0 0\n0 1 0\n"
)
_TRIANGLE_OBJ = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"

#: small malformed files whose errors once leaked library text ("index -1000000000 is out of
#: bounds for axis 0 with size 3", "cannot reshape array of size 2 into shape (4,4)",
#: "'list' object has no attribute 'get'"): name -> (filename, bytes, what the message names)
MALFORMED = {
    "obj-negative-index": ("neg.obj", _TRIANGLE_OBJ + b"f -1000000000 1 2\n", "face 1 (line 4)"),
    "obj-index-past-end": ("big.obj", _TRIANGLE_OBJ + b"f 1000000000 1 2\n", "face 1 (line 4)"),
    "obj-not-numbers": ("text.obj", b"v a b c\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "as OBJ"),
    "node-matrix-2": (
        "m.glb",
        _gltf_variant(lambda d: d["nodes"][0].update(matrix=[1, 2])),
        "node 0: matrix must be 16 finite numbers",
    ),
    "node-translation": (
        "t.glb",
        _gltf_variant(lambda d: d["nodes"][0].update(translation=[1])),
        "node 0: translation",
    ),
    "node-rotation": (
        "r.glb",
        _gltf_variant(lambda d: d["nodes"][0].update(rotation="x")),
        "node 0: rotation",
    ),
    "accessor-is-a-list": (
        "a.glb",
        _gltf_variant(lambda d: d.update(accessors=[[1, 2]])),
        "accessor 0 must be an object",
    ),
    "view-is-a-list": (
        "v.glb",
        _gltf_variant(lambda d: d.update(bufferViews=[[1]])),
        "buffer view 0 must be an object",
    ),
    "attributes-list": (
        "l.glb",
        _gltf_variant(lambda d: _prim(d).update(attributes=[0])),
        "mesh 0 primitive 0: attributes",
    ),
    "primitives-object": (
        "p.glb",
        _gltf_variant(lambda d: d["meshes"][0].update(primitives={})),
        "mesh 0: 'primitives'",
    ),
    "scene-out-of-range": ("s.glb", _gltf_variant(lambda d: d.update(scene=5)), "'scene' is 5"),
    "child-out-of-range": (
        "c.glb",
        _gltf_variant(lambda d: d["nodes"][0].update(children=[9])),
        "node 0: child 0 is 9",
    ),
    "indices-out-of-range": (
        "i.glb",
        _gltf_variant(lambda d: _prim(d).update(indices=99)),
        "indices is 99",
    ),
    "no-position": (
        "n.glb",
        _gltf_variant(lambda d: _prim(d)["attributes"].pop("POSITION")),
        "no POSITION",
    ),
    "indices-not-triples": (
        "3.glb",
        _gltf_variant(lambda d: d["accessors"][2].update(count=2)),
        "not a multiple of 3",
    ),
    "type-unknown": (
        "t7.glb",
        _gltf_variant(lambda d: d["accessors"][0].update(type="VEC7")),
        "accessor 0: type",
    ),
    "material-out-of-range": (
        "mo.glb",
        _gltf_variant(lambda d: _prim(d).update(material=3)),
        "material is 3",
    ),
    "colour-a-string": (
        "bc.glb",
        _gltf_variant(
            lambda d: d.update(materials=[{"pbrMetallicRoughness": {"baseColorFactor": "red"}}])
        ),
        "material 0: baseColorFactor",
    ),
    "stride-too-small": (
        "st.glb",
        _gltf_variant(lambda d: d["bufferViews"][0].update(byteStride=1)),
        "byteStride 1",
    ),
    "glb-cut-short": (
        "cut.glb",
        b"glTF\x02\x00\x00\x00\x20\x00\x00\x00\xff\xff\x00\x00JSON{}",
        "truncated",
    ),
    "gltf-json-list": ("list.gltf", b"[1, 2]", "must be an object"),
    "ply-negative-index": ("neg.ply", _PLY_HEAD + b"3 0 1 -1000000000\n", "triangle 0"),
    "ply-not-numbers": ("text.ply", _PLY_HEAD + b"3 0 1 zz\n", "as PLY"),
    "off-index-past-end": (
        "big.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
        "face 0 (line 6)",
    ),
    "off-short-vertex": ("short.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1\n3 0 1 2\n", "as OFF"),
    "zip-not-a-zip": ("junk.zip", b"PK\x03\x04" + bytes(100), "not a readable zip"),
}

#: phrases of Python, numpy, trimesh or Pillow that must never reach a user
INTERNAL_PHRASES = (
    "axis",
    "reshape",
    "object has no attribute",
    "Traceback",
    "list index",
    "not aligned",
    "could not convert",
    "inhomogeneous",
    "Error:",
    "Error(",
    "dtype",
    "string indices",
    "<_io.",
    "0x7f",
    "not subscriptable",
    "unhashable",
    "NoneType",
    "Iteration limit",
    "not associated with a value",
    "out of bounds for",
)
