"""A client generated from /openapi.json by openapi-python-client (the common Python generator)
has every render endpoint, and a typed RenderRequest through it draws the same PNG as the same
JSON posted by hand."""

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import httpx
import pytest

from server.app import create_app
from server.settings import Settings

PACKAGE = "shade_table_client"


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    root = tmp_path_factory.mktemp("openapi-client")
    schema = root / "openapi.json"
    app = create_app(Settings(data_dir=root / "data", renderer=False))
    schema.write_text(json.dumps(app.openapi()))
    tools = Path(sys.executable).parent  # the generator, and the ruff it formats its output with
    out = subprocess.run(
        [
            *(str(tools / "openapi-python-client"), "generate", "--path", str(schema)),
            *("--output-path", str(root / PACKAGE), "--meta", "none"),
        ],
        env={**os.environ, "PATH": f"{tools}{os.pathsep}{os.environ.get('PATH', '')}"},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    # Every schema was taken: a refused one is reported and its models and endpoints dropped.
    assert "Unable to" not in out.stdout, out.stdout
    assert "Endpoint will not be generated" not in out.stdout, out.stdout
    sys.path.insert(0, str(root))
    try:
        yield importlib.import_module(PACKAGE)
    finally:
        sys.path.remove(str(root))


def test_generated_client_has_every_render_endpoint(generated):
    for module in ("render_api_render_post", "render_sheet_api_render_sheet_post"):
        importlib.import_module(f"{PACKAGE}.api.render.{module}")
    importlib.import_module(f"{PACKAGE}.api.render.render_turntable_api_render_turntable_post")
    models = importlib.import_module(f"{PACKAGE}.models")
    for name in ("RenderRequest", "SheetRequest", "TurntableRequest", "Light", "Outline"):
        assert hasattr(models, name), name


def test_typed_render_request_draws_the_torus(generated, live_server):
    models = importlib.import_module(f"{PACKAGE}.models")
    render = importlib.import_module(f"{PACKAGE}.api.render.render_api_render_post")
    body = models.RenderRequest(
        mesh="torus",
        ramp="lander-oneshad",
        size=[96, 64],
        light=models.Light(direction=[1.0, 0.5, 0.5]),
        outline=models.Outline(silhouette=models.SilhouetteLine(width=3.0)),
    )
    with generated.Client(base_url=live_server.url.rstrip("/"), timeout=60) as client:
        answer = render.sync_detailed(client=client, body=body)
    assert answer.status_code == 200, answer.content[:300]
    assert answer.headers["content-type"] == "image/png"
    by_hand = httpx.post(
        live_server.url + "api/render",
        json={
            "mesh": "torus",
            "ramp": "lander-oneshad",
            "size": [96, 64],
            "light": {"direction": [1.0, 0.5, 0.5]},
            "outline": {"silhouette": {"width": 3.0}},
        },
        timeout=60,
    )
    assert by_hand.status_code == 200
    assert answer.content == by_hand.content


def _leaf_defaults(node, path=""):
    """(path, schema, default) for every schema in the document that states a default."""
    if isinstance(node, dict):
        if "default" in node:
            yield path, node, node["default"]
        for key, value in node.items():
            yield from _leaf_defaults(value, f"{path}/{key}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _leaf_defaults(value, f"{path}/{i}")


def _allows(schema: dict, value) -> bool:
    """The checks a generator makes of a default: type, bounds, choices (anyOf: any branch)."""
    if "anyOf" in schema or "oneOf" in schema:
        return any(_allows(branch, value) for branch in schema.get("anyOf", schema.get("oneOf")))
    kind = schema.get("type")
    if kind == "null":
        return value is None
    if kind in ("number", "integer"):
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        if kind == "integer" and not float(value).is_integer():
            return False
        return all(
            check
            for check in (
                "minimum" not in schema or value >= schema["minimum"],
                "maximum" not in schema or value <= schema["maximum"],
                "exclusiveMinimum" not in schema or value > schema["exclusiveMinimum"],
                "exclusiveMaximum" not in schema or value < schema["exclusiveMaximum"],
            )
        )
    if kind == "string" and not isinstance(value, str):
        return False
    if kind == "boolean" and not isinstance(value, bool):
        return False
    if kind == "array" and not isinstance(value, list):
        return False
    if "enum" in schema and value not in schema["enum"]:
        return False
    return "const" not in schema or value == schema["const"]


def test_every_default_in_the_document_is_valid_against_its_schema(tmp_path):
    schema = create_app(Settings(data_dir=tmp_path, renderer=False)).openapi()
    checked = 0
    for path, node, default in _leaf_defaults(schema["components"]):
        assert not isinstance(default, dict), f"{path}: an object default generators refuse"
        if any(key in node for key in ("type", "anyOf", "oneOf", "enum", "const")):
            assert _allows(node, default), f"{path}: default {default!r} is not valid"
            checked += 1
    assert checked > 50  # every render field states one
