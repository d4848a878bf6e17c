"""The OpenAPI schema: a snapshot (regenerate: SHADE_TABLE_UPDATE_SNAPSHOT=1), and its examples
work when pasted."""

import json
import os
from pathlib import Path

import pytest

SNAPSHOT = Path(__file__).with_name("openapi.json")


@pytest.fixture(scope="module")
def schema(live_server):
    with live_server.client() as c:
        r = c.get("openapi.json")
        assert r.status_code == 200
        assert c.get("docs").status_code == 200
        return r.json()


def test_snapshot(schema):
    if os.environ.get("SHADE_TABLE_UPDATE_SNAPSHOT") == "1":
        SNAPSHOT.write_text(json.dumps(schema, indent=2, sort_keys=True) + "\n")
    # A missing snapshot is a failure, not a fresh one: a lost file must not pass unreviewed.
    assert SNAPSHOT.is_file(), (
        f"no OpenAPI snapshot at {SNAPSHOT}: write it with SHADE_TABLE_UPDATE_SNAPSHOT=1"
    )
    assert json.loads(SNAPSHOT.read_text()) == schema, (
        "the API changed: review it and regenerate with SHADE_TABLE_UPDATE_SNAPSHOT=1"
    )


def test_required_paths(schema):
    paths = schema["paths"]
    for path, method in [
        ("/api/health", "get"),
        ("/api/ramps/sample", "post"),
        ("/api/ramps/export", "post"),
        ("/api/ramps/import", "post"),
        ("/api/presets", "get"),
        ("/api/ramps", "post"),
        ("/api/ramps", "get"),
        ("/api/ramps/{ramp_id}", "put"),
        ("/api/ramps/{ramp_id}", "delete"),
        ("/api/ramps/{ramp_id}/texture.{ext}", "get"),
        ("/api/meshes", "post"),
        ("/api/meshes/{mesh_id}", "delete"),
        ("/api/render", "post"),
        ("/api/render/sheet", "post"),
        ("/api/render/turntable", "post"),
    ]:
        assert method in paths[path], (method, path)


def _examples(schema):
    for path, item in schema["paths"].items():
        for method, op in item.items():
            content = op.get("requestBody", {}).get("content", {}).get("application/json")
            if not content:
                continue
            for name, ex in (content.get("examples") or {}).items():
                yield path, method, name, ex["value"]
            ref = content["schema"].get("$ref", "")
            model = schema["components"]["schemas"].get(ref.rsplit("/", 1)[-1], {})
            for i, ex in enumerate(model.get("examples", [])):
                yield path, method, f"schema[{i}]", ex


def test_examples_work_when_pasted(schema, live_server):
    renders = live_server.renders
    seen = 0
    with live_server.client() as c:
        for path, method, name, example in _examples(schema):
            if path.startswith("/api/render") and not renders:
                continue
            if "{" in path:
                continue
            r = c.request(method.upper(), path.lstrip("/"), json=example)
            assert r.status_code < 300, f"{method} {path} example {name}: {r.text[:300]}"
            seen += 1
    assert seen >= 5


def _resolve(schema, node):
    """Follow $ref and the anyOf [X, null] of an optional field down to X."""
    while True:
        if "$ref" in node:
            node = schema["components"]["schemas"][node["$ref"].rsplit("/", 1)[1]]
        elif "anyOf" in node and len(node["anyOf"]) == 2 and {"type": "null"} in node["anyOf"]:
            node = next(n for n in node["anyOf"] if n != {"type": "null"})
        else:
            return node


def _field(schema, model, dotted):
    node = schema["components"]["schemas"][model]
    prop = None
    for part in dotted.split("."):
        prop = _resolve(schema, node)["properties"][part]
        node = prop
    return prop


def test_nested_render_fields_are_typed_with_ranges_and_defaults(schema):
    width = _field(schema, "RenderRequest", "outline.silhouette.width")
    assert (width["type"], width["minimum"], width["maximum"], width["default"]) == (
        "number",
        0,
        64.0,
        2.0,
    )
    assert width["description"]
    yaw = _field(schema, "RenderRequest", "camera.yaw")
    assert (yaw["type"], yaw["default"], yaw["minimum"], yaw["maximum"]) == (
        "number",
        30.0,
        -3600,
        3600,
    )
    msaa = _field(schema, "RenderRequest", "antialias.msaa")
    assert msaa["enum"] == [1, 2, 4, 8, 16] and msaa["default"] == 4
    assert _field(schema, "RenderRequest", "quality")["enum"] == ["full", "draft"]
    assert _field(schema, "SheetRequest", "size")["default"] == [256, 256]
    assert _field(schema, "TurntableRequest", "frames")["maximum"] == 360


def _untyped(schema, node, path, seen):
    """Every property below ``node`` with no type, enum, reference or union."""
    node = _resolve(schema, node)
    found = []
    for alt in node.get("anyOf", []) + node.get("oneOf", []):
        found += _untyped(schema, alt, path, seen)
    for name, prop in node.get("properties", {}).items():
        if not any(k in prop for k in ("type", "enum", "$ref", "anyOf", "oneOf", "const")):
            found.append(f"{path}.{name}")
        key = json.dumps(prop, sort_keys=True)
        if key not in seen:
            seen.add(key)
            found += _untyped(schema, prop, f"{path}.{name}", seen)
    if "items" in node:
        found += _untyped(schema, node["items"], f"{path}[]", seen)
    for item in node.get("prefixItems", []):
        found += _untyped(schema, item, f"{path}[]", seen)
    return found


@pytest.mark.parametrize("model", ["RenderRequest", "SheetRequest", "TurntableRequest"])
def test_no_untyped_property_in_render_requests(schema, model):
    root = schema["components"]["schemas"][model]
    assert _untyped(schema, root, model, set()) == []
    assert root["additionalProperties"] is False


def test_render_defaults_route_is_the_schema_default(live_server, schema):
    with live_server.client() as c:
        body = c.get("api/render/defaults").json()
    defaults = body["request"]
    assert defaults["camera"]["yaw"] == _field(schema, "RenderRequest", "camera.yaw")["default"]
    assert defaults["outline"]["silhouette"]["width"] == 2.0
    assert defaults["size"] == [512, 512] and defaults["quality"] == "full"
    assert defaults["outline"]["boundary"] is None and defaults["rim"] is None
    assert body["parts_on"]["outline.boundary"] == {"width": 1.0, "color": "#000000"}
    assert body["parts_on"]["rim"]["lit_only"] is True
