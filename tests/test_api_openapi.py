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
