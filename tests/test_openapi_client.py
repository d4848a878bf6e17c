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
        [str(tools / "openapi-python-client"), "generate", "--path", str(schema)]
        + ["--output-path", str(root / PACKAGE), "--meta", "none"],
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
