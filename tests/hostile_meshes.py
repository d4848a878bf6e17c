"""Small hostile mesh uploads, built in memory: each is a few bytes to a megabyte that a naive
loader turns into gigabytes, a hang or a leaked traceback (issue 8, items 2, 5 and 7).

Every builder returns ``(filename, bytes)``. Nothing here is written to the repository; tests
and the hostile-input script build the files when they run.
"""

from __future__ import annotations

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
    # rebuild tex.png's entry by hand: a deflate stream of zeros, sizes that lie
    comp = zlib.compressobj(9, zlib.DEFLATED, -15)
    zeros = bytes(MiB)
    stream = b"".join(comp.compress(zeros) for _ in range(inflated // MiB)) + comp.flush()
    crc = 0
    for _ in range(inflated // MiB):
        crc = zlib.crc32(zeros, crc)
    return "bomb.zip", _replace_member(raw, "tex.png", stream, crc, declared)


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
    """``faces`` faces of ``sides`` corners over ``sides`` vertices: each fans to sides − 2
    triangles (20k × 253 = 5.06M, just over the default limit) from a small file."""
    t = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    verts = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1).astype(np.float32)
    fmt = "binary_little_endian" if binary else "ascii"
    head = (
        f"ply\nformat {fmt} 1.0\nelement vertex {sides}\nproperty float x\n"
        f"property float y\nproperty float z\nelement face {faces}\n"
        f"property list uchar {'uchar' if binary else 'int'} vertex_indices\nend_header\n"
    ).encode()
    if binary:
        row = struct.pack("<B", sides) + np.arange(sides, dtype=np.uint8).tobytes()
        return "polygons.ply", head + verts.tobytes() + row * faces
    vlines = "".join(f"{x:g} {y:g} {z:g}\n" for x, y, z in verts)
    row = f"{sides} " + " ".join(map(str, range(sides))) + "\n"
    return "polygons-ascii.ply", head + vlines.encode() + row.encode() * faces


def polygon_off(sides: int = 255, faces: int = 20_000) -> tuple[str, bytes]:
    _, ply = polygon_ply(sides, 1, binary=False)
    verts = ply.split(b"end_header\n", 1)[1].split(b"\n")[:sides]
    row = (f"{sides} " + " ".join(map(str, range(sides))) + "\n").encode()
    return "polygons.off", (
        f"OFF\n{sides} {faces} 0\n".encode() + b"\n".join(verts) + b"\n" + row * faces
    )


def polygon_obj(sides: int = 255, faces: int = 20_000) -> tuple[str, bytes]:
    _, ply = polygon_ply(sides, 1, binary=False)
    verts = ply.split(b"end_header\n", 1)[1].split(b"\n")[:sides]
    row = ("f " + " ".join(str(i + 1) for i in range(sides)) + "\n").encode()
    return "polygons.obj", b"".join(b"v " + v + b"\n" for v in verts) + row * faces


def ramp_png(size: int = 4096) -> tuple[str, bytes]:
    """~65 KB: a size² one-colour PNG for ramp import (a strip needs one row)."""
    return "ramp.png", png(size, size, "RGBA")


ATTACKS = {
    "dataless-accessor": dataless_accessor,
    "sparse-accessor": sparse_accessor,
    "dataless-indices": dataless_indices,
    "shared-texture": shared_texture,
    "huge-texture": huge_texture,
    "zip-bomb": zip_bomb,
    "polygon-ply": polygon_ply,
    "polygon-ply-ascii": lambda: polygon_ply(binary=False),
    "polygon-off": polygon_off,
    "polygon-obj": polygon_obj,
    "cyclic-nodes": cyclic_nodes,
}
