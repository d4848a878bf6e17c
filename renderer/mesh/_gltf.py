"""The glTF JSON checked before trimesh reads a byte of it.

trimesh trusts the JSON: an accessor's ``count`` becomes ``np.zeros(count)`` (180M without a
buffer view: 6 GB from a 500-byte file), a two-number ``matrix`` a numpy reshape error, a node
that is its own ancestor an "Iteration limit exceeded", a list where an object belongs
"'list' object has no attribute 'get'". Everything trimesh indexes is checked here, and every
refusal names the element (accessor 3, node 2, mesh 0 primitive 1) and says what is wrong.
"""

from __future__ import annotations

import base64
import json
import math
import struct
from typing import NoReturn

import numpy as np

from renderer.errors import LimitError, MeshError

_COMPONENT = {
    5120: (1, "byte"),
    5121: (1, "unsigned byte"),
    5122: (2, "short"),
    5123: (2, "unsigned short"),
    5125: (4, "unsigned int"),
    5126: (4, "float"),
}
_INDEX_TYPES = (5121, 5123, 5125)
_TYPE = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_MODES = {
    0: "points",
    1: "lines",
    2: "line loop",
    3: "line strip",
    4: "triangles",
    5: "triangle strip",
    6: "triangle fan",
}
_NODE_VECTORS = {"matrix": 16, "translation": 3, "rotation": 4, "scale": 3}


def gltf_json(data: bytes, ext: str) -> tuple[dict, memoryview | None]:
    """(the JSON object of a .gltf or .glb, a GLB's BIN chunk (a view of ``data``) or None).

    MeshError when there is no JSON object or the GLB's chunks don't fit the file.
    """
    fmt = "GLB" if ext == "glb" else "glTF"
    binary = None
    chunk = None
    if ext == "glb":
        if data[:4] != b"glTF" or len(data) < 20:
            raise MeshError("GLB: no 'glTF' magic at the start of the file", "file")
        length, kind = struct.unpack_from("<I4s", data, 12)
        if kind != b"JSON":
            raise MeshError("GLB: the first chunk is not the JSON chunk", "file")
        if 20 + length > len(data):
            raise MeshError(
                f"GLB: the JSON chunk says {length:,} bytes, but the file ends "
                f"{len(data) - 20:,} bytes after its start (truncated?)",
                "file",
            )
        text = data[20 : 20 + length]
        rest = 20 + length + (-length % 4)
        if rest + 8 <= len(data):
            binary, kind = struct.unpack_from("<I4s", data, rest)
            if kind != b"BIN\0" or rest + 8 + binary > len(data):
                raise MeshError(
                    "GLB: the chunk after the JSON is not a BIN chunk that fits in the file "
                    "(truncated?)",
                    "file",
                )
            chunk = memoryview(data)[rest + 8 : rest + 8 + binary]
    else:
        text = data
    try:
        doc = json.loads(text)
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:
        where = (
            f" (line {exc.lineno}, column {exc.colno})"
            if isinstance(exc, json.JSONDecodeError)
            else ""
        )
        raise MeshError(f"{fmt}: the JSON is not valid{where}", "file") from None
    if not isinstance(doc, dict):
        raise MeshError(f"{fmt}: the JSON must be an object with 'meshes', 'nodes'...", "file")
    return doc, chunk


class _Check:
    """Typed reads of the JSON that raise MeshError in words."""

    def __init__(self, doc: dict, fmt: str):
        self.doc = doc
        self.fmt = fmt

    def fail(self, message: str) -> NoReturn:
        raise MeshError(f"{self.fmt}: {message}", "file")

    def array(self, key: str) -> list[dict]:
        """Top-level ``key``: a list of objects (absent: empty)."""
        value = self.doc.get(key)
        if value is None:
            return []
        if not isinstance(value, list):
            self.fail(f"'{key}' must be a list, got {_kind(value)}")
        for i, item in enumerate(value):
            if not isinstance(item, dict):
                self.fail(f"{_singular(key)} {i} must be an object, got {_kind(item)}")
        return value

    def integer(self, value, what: str, default: int | None = None) -> int:
        if value is None and default is not None:
            return default
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            self.fail(f"{what} must be a whole number ≥ 0, got {_show(value)}")
        return value

    def ref(self, value, what: str, items: list, name: str) -> int:
        """An index into ``items`` (the top-level array ``name``)."""
        i = self.integer(value, what)
        if i >= len(items):
            have = f"{len(items)} {name}" if len(items) != 1 else f"1 {_singular(name)}"
            self.fail(f"{what} is {i}, but the file has {have}")
        return i

    def obj(self, value, what: str) -> dict:
        if value is None:
            return {}
        if not isinstance(value, dict):
            self.fail(f"{what} must be an object, got {_kind(value)}")
        return value

    def numbers(self, value, what: str, n: int) -> None:
        if not isinstance(value, list) or len(value) != n or not all(_finite(v) for v in value):
            got = (
                f"{len(value)} value{'s' if len(value) != 1 else ''}"
                if isinstance(value, list)
                else _kind(value)
            )
            self.fail(f"{what} must be {n} finite numbers, got {got}")


def check_gltf(doc: dict, fmt: str, limits, bin_chunk: memoryview | None = None) -> None:
    """Every index in range, every count affordable (instances included), the node graph a
    tree, every sparse index inside its accessor. ``bin_chunk``: a GLB's BIN chunk, which a
    buffer without a uri is."""
    c = _Check(doc, fmt)
    binary = None if bin_chunk is None else len(bin_chunk)
    sizes = [
        c.integer(b.get("byteLength"), f"buffer {i}: byteLength")
        for i, b in enumerate(c.array("buffers"))
    ]
    for i, b in enumerate(c.array("buffers")):
        if "uri" in b and not isinstance(b["uri"], str):
            c.fail(f"buffer {i}: uri must be a string, got {_kind(b['uri'])}")
        if i == 0 and "uri" not in b and fmt == "GLB" and sizes[0] > (binary or 0):
            c.fail(f"buffer 0 says {sizes[0]:,} bytes, but the BIN chunk holds {binary or 0:,}")
    views = c.array("bufferViews")
    for i, v in enumerate(views):
        buf = c.ref(v.get("buffer"), f"buffer view {i}: buffer", sizes, "buffers")
        offset = c.integer(v.get("byteOffset"), f"buffer view {i}: byteOffset", 0)
        length = c.integer(v.get("byteLength"), f"buffer view {i}: byteLength")
        if "byteStride" in v and c.integer(v["byteStride"], f"buffer view {i}: byteStride") < 1:
            c.fail(f"buffer view {i}: byteStride must be at least 1")
        if offset + length > sizes[buf]:
            c.fail(
                f"buffer view {i} ({offset:,} + {length:,} bytes) reaches past the end of "
                f"buffer {buf} ({sizes[buf]:,} bytes)"
            )
    accessors = c.array("accessors")
    elements = [_check_accessor(c, i, a, views) for i, a in enumerate(accessors)]
    _check_budget(c, accessors, elements, limits)
    meshes = c.array("meshes")
    _check_compression(c, meshes)
    per_mesh = _check_meshes(c, meshes, accessors, limits)
    _check_materials(c)
    _check_nodes(c, meshes)
    _check_instanced(c, per_mesh, limits)
    if any("sparse" in a for a in accessors):
        _check_sparse_indices(c, accessors, views, _buffers(c, bin_chunk))


def _check_accessor(c: _Check, i: int, a: dict, views: list[dict]) -> int:
    """Checks accessor ``i`` against its buffer view; returns its element size in bytes."""
    what = f"accessor {i}"
    count = c.integer(a.get("count"), f"{what}: count")
    if a.get("componentType") not in _COMPONENT:
        c.fail(
            f"{what}: componentType {_show(a.get('componentType'))} is not one of "
            f"{', '.join(map(str, _COMPONENT))}"
        )
    if a.get("type") not in _TYPE:
        c.fail(f"{what}: type {_show(a.get('type'))} is not one of {', '.join(_TYPE)}")
    component, _ = _COMPONENT[a["componentType"]]
    size = component * _TYPE[a["type"]]
    if "bufferView" in a:
        v = c.ref(a["bufferView"], f"{what}: bufferView", views, "buffer views")
        offset = c.integer(a.get("byteOffset"), f"{what}: byteOffset", 0)
        stride = views[v].get("byteStride") or size
        if stride < size:
            c.fail(
                f"buffer view {v}: byteStride {stride} is less than the {size} bytes of "
                f"one element of {what}"
            )
        need = offset + (stride * (count - 1) + size if count else 0)
        if need > views[v]["byteLength"]:
            c.fail(
                f"{what} ({count:,} elements of {size} bytes) reaches past the end of buffer "
                f"view {v} ({views[v]['byteLength']:,} bytes)"
            )
    if "sparse" in a:
        s = c.obj(a["sparse"], f"{what}: sparse")
        n = c.integer(s.get("count"), f"{what}: sparse count")
        if n > count:
            c.fail(f"{what}: sparse count {n:,} is more than its {count:,} elements")
        for part, each in (("indices", None), ("values", size)):
            p = c.obj(s.get(part), f"{what}: sparse {part}")
            v = c.ref(
                p.get("bufferView"), f"{what}: sparse {part} bufferView", views, "buffer views"
            )
            offset = c.integer(p.get("byteOffset"), f"{what}: sparse {part} byteOffset", 0)
            if each is None:
                if p.get("componentType") not in _INDEX_TYPES:
                    c.fail(f"{what}: sparse indices must be unsigned byte, short or int")
                each = _COMPONENT[p["componentType"]][0]
            if offset + n * each > views[v]["byteLength"]:
                c.fail(f"{what}: its {n:,} sparse {part} reach past the end of buffer view {v}")
    return size


def _check_budget(c: _Check, accessors: list[dict], elements: list[int], limits) -> None:
    """What trimesh allocates for the accessors: count × element size each, data or not."""
    need = [a["count"] * size for a, size in zip(accessors, elements, strict=True)]
    total = sum(need)
    if total > limits.max_accessor_bytes:
        i = max(range(len(need)), key=need.__getitem__)
        a = accessors[i]
        kind = _COMPONENT[a["componentType"]][1]
        data = "" if "bufferView" in a else " (no buffer view: zero-filled)"
        if "sparse" in a:
            data = " (sparse over a zero-filled base)"
        raise LimitError(
            f"{c.fmt}: accessor {i} declares {a['count']:,} {a['type']} {kind} elements"
            f"{data}, {need[i]:,} bytes; all accessors together need {total:,} bytes, over "
            f"the limit of {limits.max_accessor_bytes:,}",
            "file",
        )


def _check_meshes(c: _Check, meshes: list[dict], accessors: list[dict], limits) -> list[int]:
    """-> the triangles of each mesh (all its primitives)."""
    per_mesh = []
    for m, mesh in enumerate(meshes):
        triangles = 0
        prims = mesh.get("primitives")
        if not isinstance(prims, list):
            c.fail(f"mesh {m}: 'primitives' must be a list, got {_kind(prims)}")
        for p, prim in enumerate(prims):
            where = f"mesh {m} primitive {p}"
            prim = c.obj(prim, where)
            attrs = c.obj(prim.get("attributes"), f"{where}: attributes")
            for key, value in attrs.items():
                c.ref(value, f"{where}: attribute {key}", accessors, "accessors")
            mode = prim.get("mode", 4)
            if mode not in _MODES:
                c.fail(f"{where}: mode {_show(mode)} is not a primitive mode (0 to 6)")
            if "POSITION" not in attrs:
                c.fail(f"{where} has no POSITION attribute")
            pos_i = attrs["POSITION"]
            pos = accessors[pos_i]
            if pos["type"] != "VEC3":
                c.fail(f"accessor {pos_i} (POSITION of {where}) must be VEC3, got {pos['type']}")
            if "bufferView" not in pos and "sparse" not in pos and not prim.get("extensions"):
                c.fail(
                    f"accessor {pos_i} (POSITION of {where}) has no data: no buffer view, "
                    "no sparse values, no compression extension"
                )
            if pos["count"] > limits.max_vertices:
                raise LimitError(
                    f"{c.fmt}: accessor {pos_i} (POSITION of {where}) has {pos['count']:,} "
                    f"vertices, over the limit of {limits.max_vertices:,}",
                    "file",
                )
            count = pos["count"]
            if "indices" in prim:
                i = c.ref(prim["indices"], f"{where}: indices", accessors, "accessors")
                idx = accessors[i]
                if idx["type"] != "SCALAR" or idx["componentType"] not in _INDEX_TYPES:
                    c.fail(
                        f"accessor {i} (indices of {where}) must be SCALAR unsigned byte, "
                        f"short or int, got {idx['type']} "
                        f"{_COMPONENT[idx['componentType']][1]}"
                    )
                count = idx["count"]
            if mode == 4 and count % 3:
                c.fail(
                    f"{where} draws triangles from {count:,} "
                    f"{'indices' if 'indices' in prim else 'vertices'}, which is not a "
                    "multiple of 3"
                )
            if mode == 4:
                triangles += count // 3
            elif mode in (5, 6):
                triangles += max(count - 2, 0)
            if "material" in prim:
                c.ref(prim["material"], f"{where}: material", c.array("materials"), "materials")
        per_mesh.append(triangles)
    if sum(per_mesh) > limits.max_triangles:
        raise LimitError(
            f"{c.fmt}: the meshes declare {sum(per_mesh):,} triangles, over the limit of "
            f"{limits.max_triangles:,}",
            "file",
        )
    return per_mesh


#: compressed geometry trimesh can't decode: it reads the zero-filled accessors as triangles
#: of zero area ("all triangles are degenerate"), so the file is refused by name instead
_COMPRESSION = {
    "KHR_draco_mesh_compression": "Draco",
    "EXT_meshopt_compression": "meshopt",
    "KHR_meshopt_compression": "meshopt",
}


def _check_compression(c: _Check, meshes: list[dict]) -> None:
    def refuse(ext: str, where: str) -> NoReturn:
        name = _COMPRESSION[ext]
        c.fail(
            f"{where} uses {name} compression ({ext}), which this server does not read: "
            f"re-export without {name} compression"
        )

    for m, mesh in enumerate(meshes):
        prims = mesh.get("primitives")
        for p, prim in enumerate(prims if isinstance(prims, list) else []):
            exts = prim.get("extensions") if isinstance(prim, dict) else None
            for ext in exts if isinstance(exts, dict) else ():
                if ext in _COMPRESSION:
                    refuse(ext, f"mesh {m} primitive {p}")
    for i, v in enumerate(c.array("bufferViews")):
        exts = v.get("extensions")
        for ext in exts if isinstance(exts, dict) else ():
            if ext in _COMPRESSION:
                refuse(ext, f"buffer view {i}")
    required = c.doc.get("extensionsRequired")
    for ext in required if isinstance(required, list) else ():
        if ext in _COMPRESSION:
            refuse(ext, "the file")


def _check_instanced(c: _Check, per_mesh: list[int], limits) -> None:
    """Each node that uses a mesh draws all of its triangles again: count them from the node
    graph before trimesh expands one copy per node (1,600 nodes of one 3,000-triangle mesh:
    a 238 KB file, 4.8M triangles). trimesh walks the scene's roots and each (parent, child)
    edge once, so a node's instances are at most its edges in; without scenes it takes each
    mesh once (already counted)."""
    nodes, scenes = c.array("nodes"), c.array("scenes")
    if not scenes:
        return
    roots = scenes[c.doc.get("scene", 0)].get("nodes", [])
    edges_in = [0] * len(nodes)
    seen: set[tuple[int, int]] = set()
    todo = [(-1, r) for r in roots]
    while todo:
        edge = todo.pop()
        if edge in seen:
            continue
        seen.add(edge)
        edges_in[edge[1]] += 1
        todo += [(edge[1], ch) for ch in nodes[edge[1]].get("children", [])]
    uses = [0] * len(per_mesh)
    for i, node in enumerate(nodes):
        if "mesh" in node:
            uses[node["mesh"]] += edges_in[i]
    drawn = sum(u * t for u, t in zip(uses, per_mesh, strict=True))
    if drawn > limits.max_triangles:
        m = max(range(len(per_mesh)), key=lambda i: uses[i] * per_mesh[i])
        raise LimitError(
            f"{c.fmt}: its nodes draw {sum(uses):,} instances of its meshes, "
            f"{drawn:,} triangles in all (mesh {m}, {per_mesh[m]:,} triangles, drawn "
            f"{uses[m]:,} times), over the limit of {limits.max_triangles:,}",
            "file",
        )


def _buffers(c: _Check, bin_chunk: memoryview | None) -> list[memoryview | None]:
    """Each buffer's bytes where the file holds them (the BIN chunk, a base64 ``data:`` uri);
    None for a buffer in another file."""
    out: list[memoryview | None] = []
    for i, b in enumerate(c.array("buffers")):
        uri = b.get("uri")
        if uri is None:
            out.append(bin_chunk if i == 0 else None)
        elif uri.startswith("data:") and ";base64," in uri[:200]:
            try:
                out.append(memoryview(base64.b64decode(uri.split(",", 1)[1], validate=False)))
            except ValueError:
                out.append(None)  # trimesh's own words for it, later
        else:
            out.append(None)
    return out


def _check_sparse_indices(
    c: _Check, accessors: list[dict], views: list[dict], buffers: list[memoryview | None]
) -> None:
    """A sparse accessor's indices must fall inside its ``count`` (the spec; trimesh does not
    look, and a consumer that applies them writes past the array)."""
    for i, a in enumerate(accessors):
        if "sparse" not in a:
            continue
        s = a["sparse"]
        p = s["indices"]
        view = views[p["bufferView"]]
        data = buffers[view["buffer"]]
        if data is None or not s["count"]:
            continue
        start = view.get("byteOffset", 0) + p.get("byteOffset", 0)
        dtype = np.dtype({5121: "<u1", 5123: "<u2", 5125: "<u4"}[p["componentType"]])
        if start + s["count"] * dtype.itemsize > len(data):
            continue  # a data: uri shorter than its byteLength: trimesh's read refuses it
        idx = np.frombuffer(data, dtype=dtype, count=s["count"], offset=start)
        if idx.size and int(idx.max()) >= a["count"]:
            j = int(np.argmax(idx >= a["count"]))
            c.fail(
                f"accessor {i}: sparse index {j} is {int(idx[j]):,}, but the accessor has "
                f"{a['count']:,} elements"
            )


def _check_materials(c: _Check) -> None:
    textures, images = c.array("textures"), c.array("images")
    views = c.array("bufferViews")
    for i, mat in enumerate(c.array("materials")):
        pbr = c.obj(mat.get("pbrMetallicRoughness"), f"material {i}: pbrMetallicRoughness")
        if "baseColorFactor" in pbr:
            c.numbers(pbr["baseColorFactor"], f"material {i}: baseColorFactor", 4)
        for key in ("baseColorTexture", "metallicRoughnessTexture"):
            if key in pbr:
                tex = c.obj(pbr[key], f"material {i}: {key}")
                c.ref(tex.get("index"), f"material {i}: {key} index", textures, "textures")
        for key in ("normalTexture", "occlusionTexture", "emissiveTexture"):
            if key in mat:
                tex = c.obj(mat[key], f"material {i}: {key}")
                c.ref(tex.get("index"), f"material {i}: {key} index", textures, "textures")
    for i, tex in enumerate(textures):
        if "source" in tex:
            c.ref(tex["source"], f"texture {i}: source", images, "images")
    for i, img in enumerate(images):
        if "bufferView" in img:
            c.ref(img["bufferView"], f"image {i}: bufferView", views, "buffer views")
        elif "uri" in img and not isinstance(img["uri"], str):
            c.fail(f"image {i}: uri must be a string, got {_kind(img['uri'])}")


def _check_nodes(c: _Check, meshes: list[dict]) -> None:
    nodes = c.array("nodes")
    cameras = c.array("cameras")
    for i, node in enumerate(nodes):
        children = node.get("children", [])
        if not isinstance(children, list):
            c.fail(f"node {i}: 'children' must be a list, got {_kind(children)}")
        for j, child in enumerate(children):
            c.ref(child, f"node {i}: child {j}", nodes, "nodes")
        if "mesh" in node:
            c.ref(node["mesh"], f"node {i}: mesh", meshes, "meshes")
        if "camera" in node:
            c.ref(node["camera"], f"node {i}: camera", cameras, "cameras")
        for key, n in _NODE_VECTORS.items():
            if key in node:
                c.numbers(node[key], f"node {i}: {key}", n)
    scenes = c.array("scenes")
    if "scene" in c.doc:
        c.ref(c.doc["scene"], "'scene'", scenes, "scenes")
    for s, scene in enumerate(scenes):
        roots = scene.get("nodes", [])
        if not isinstance(roots, list):
            c.fail(f"scene {s}: 'nodes' must be a list, got {_kind(roots)}")
        for j, root in enumerate(roots):
            c.ref(root, f"scene {s}: node {j}", nodes, "nodes")
    _check_tree(c, nodes)


def _check_tree(c: _Check, nodes: list[dict]) -> None:
    """No node may be its own ancestor (depth-first, iterative: a deep chain is no crash)."""
    state = [0] * len(nodes)  # 0 unseen, 1 on the current path, 2 done
    for root in range(len(nodes)):
        if state[root]:
            continue
        path = [root]
        stack = [iter(nodes[root].get("children", []))]
        state[root] = 1
        while stack:
            child = next(stack[-1], None)
            if child is None:
                state[path.pop()] = 2
                stack.pop()
            elif state[child] == 1:
                loop = [*path[path.index(child) :], child]
                shown = " → ".join(map(str, loop[:8])) + (" → …" if len(loop) > 8 else "")
                c.fail(
                    f"node {child} is its own ancestor (nodes {shown}): the node "
                    "hierarchy must be a tree"
                )
            elif state[child] == 0:
                state[child] = 1
                path.append(child)
                stack.append(iter(nodes[child].get("children", [])))


def _finite(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _kind(value) -> str:
    return {
        dict: "an object",
        list: "a list",
        str: "a string",
        bool: "true/false",
        type(None): "null",
    }.get(type(value), "a number")


def _show(value) -> str:
    text = json.dumps(value) if not isinstance(value, float) or math.isfinite(value) else "∞"
    return text if len(text) <= 40 else text[:40] + "…"


def _singular(name: str) -> str:
    return {
        "bufferViews": "buffer view",
        "buffer views": "buffer view",
        "accessors": "accessor",
        "meshes": "mesh",
        "nodes": "node",
        "scenes": "scene",
        "materials": "material",
        "textures": "texture",
        "images": "image",
        "buffers": "buffer",
        "cameras": "camera",
    }.get(name, name)
