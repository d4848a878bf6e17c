"""One render contract: the API and the CLI take the same JSON, check it in the same words, and
draw the same pixels."""

import io
import json

import numpy as np
import pytest
from PIL import Image

from renderer.render.params import RenderParams
from tests.test_cli import run_cli

REQUEST = {
    "mesh": "torus",
    "ramp": {
        "stops": [
            {"position": 0, "color": "#303050"},
            {"position": 0.4, "color": "#c0c0ff"},
            {"position": 0.9, "color": "#ffffff"},
        ],
        "width": 16,
    },
    "size": [160, 120],
    "camera": {"yaw": 50, "pitch": 35, "zoom": 1.2},
    "light": {"azimuth": 40, "elevation": 30},
    "outline": {"silhouette": {"width": 3, "color": "#101010"}, "crease": False, "material": True},
    "background": "#ffeedd",
    "specular": {"threshold": 0.9, "color": "#ffff00"},
    "antialias": {"msaa": 2, "supersample": 2},
}


def _pixels(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))


def test_a_misspelt_nested_field_is_422_naming_it(render_client):
    r = render_client.post(
        "api/render", json={"mesh": "torus", "outline": {"silhouette": {"widht": 2}}}
    )
    assert r.status_code == 422
    err = r.json()["error"]
    assert err["field"] == "outline.silhouette.widht"
    assert err["message"] == "unknown field 'widht'"


@pytest.mark.parametrize(
    "body, field, words",
    [
        ({"camera": {"yaw": "left"}}, "camera.yaw", "must be a number"),
        ({"outline": {"silhouette": {"width": 65}}}, "outline.silhouette.width", "at most 64"),
        ({"antialias": {"msaa": 3}}, "antialias.msaa", "must be one of 1, 2, 4, 8 or 16"),
        ({"quality": "fast"}, "quality", "must be one of 'full' or 'draft'"),
        ({"light": {"direction": [0, 0, 0]}}, "light.direction", "zero vector"),
    ],
)
def test_the_cli_refuses_what_the_api_refuses_in_the_same_words(
    render_client, tmp_path, body, field, words
):
    r = render_client.post("api/render", json={"mesh": "torus", **body})
    assert r.status_code == 422 and r.json()["error"]["field"] == field
    message = r.json()["error"]["message"]
    assert words in message
    params = tmp_path / "render.json"
    params.write_text(json.dumps({"mesh": "torus", **body}))
    result = run_cli("render", "--params", str(params), "-o", str(tmp_path / "out"))
    assert result.returncode == 2
    assert result.stderr.strip() == f"error: {field}: {message}"


@pytest.mark.gl
def test_cli_params_file_gives_the_api_pixels_exactly(render_client, tmp_path):
    r = render_client.post("api/render", json=REQUEST)
    assert r.status_code == 200, r.text
    api = _pixels(r.content)
    params = tmp_path / "render.json"
    params.write_text(json.dumps(REQUEST))
    result = run_cli("render", "--params", str(params), "-o", str(tmp_path), "-q")
    assert result.returncode == 0, result.stderr
    cli = np.asarray(Image.open(tmp_path / "torus.png").convert("RGBA"))
    assert cli.shape == api.shape == (120, 160, 4)
    assert np.array_equal(cli, api)
    # ... and the picture is the request's: background in the corner, a silhouette, bands.
    assert tuple(api[0, 0]) == (0xFF, 0xEE, 0xDD, 255)
    assert len({tuple(p) for p in api.reshape(-1, 4)}) > 8


@pytest.mark.gl
def test_cli_flags_set_fields_on_top_of_the_params_file(tmp_path):
    params = tmp_path / "render.json"
    params.write_text(json.dumps({"mesh": "sphere", "size": [64, 48], "outline": False}))
    result = run_cli(
        "render",
        "--params",
        str(params),
        "-o",
        str(tmp_path),
        "-q",
        "--background",
        "#00ff00",
        "--camera-yaw",
        "10",
        "--size",
        "80x40",
    )
    assert result.returncode == 0, result.stderr
    img = np.asarray(Image.open(tmp_path / "sphere.png").convert("RGBA"))
    assert img.shape == (40, 80, 4) and tuple(img[0, 0]) == (0, 255, 0, 255)


def test_every_render_field_has_a_flag_with_help():
    from server.cli import build_parser

    sub = build_parser()._subparsers._group_actions[0].choices["render"]
    dests = {a.dest: a for a in sub._actions}
    for path in (
        "camera.yaw",
        "outline.silhouette.width",
        "outline.crease.angle",
        "antialias.supersample",
        "rim.lit_only",
        "quality",
        "light.space",
    ):
        action = dests[f"field:{path}"]
        assert action.help and "default" in action.help
    # The defaults in the help are the schema's.
    assert str(RenderParams().camera.yaw) in dests["field:camera.yaw"].help
