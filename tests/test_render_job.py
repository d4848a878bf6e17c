"""renderer/render/job.py and renderer/ramp/resolve.py: a request is resolved (ramp references,
material_ramps, the rules between fields) before anything is queued, so a request the rules
refuse is answered by a server that has no render process at all."""

import json

import httpx
import pytest

from renderer.errors import NotFoundError, ShadeTableError
from renderer.ramp import presets
from renderer.ramp.model import Ramp
from renderer.ramp.resolve import DEFAULT_RAMP, resolve
from renderer.render import job
from renderer.render.params import RampDocument, RenderParams, RenderRequest, validate

REDS = {"stops": [{"position": 0, "color": "#400000"}, {"position": 0.5, "color": "#ff0000"}]}


def test_resolve_takes_every_kind_of_reference():
    saved = Ramp.from_dict({**REDS, "name": "saved"})
    lookup = {"r-1": saved}.get
    assert resolve(None) is presets.PRESETS[DEFAULT_RAMP]
    assert resolve("lander-oneshad", lookup) is presets.PRESETS["lander-oneshad"]
    assert resolve("r-1", lookup) is saved
    assert resolve(REDS).to_dict() == Ramp.from_dict(REDS).to_dict()
    doc = RampDocument.model_validate(REDS)
    assert resolve(doc).to_dict() == doc.to_ramp().to_dict()
    with pytest.raises(NotFoundError) as err:
        resolve("r-2", lookup, "ramps[3]")
    assert err.value.field == "ramps[3]" and "no saved ramp or preset with id 'r-2'" in str(
        err.value
    )
    with pytest.raises(ShadeTableError) as err:
        resolve(7, lookup, "ramp")
    assert err.value.field == "ramp"


def test_material_ramps_become_documents_and_name_unknown_materials():
    params = RenderParams.from_dict({"material_ramps": {"upper": "lander-oneshad", "lower": REDS}})
    ready = job.with_material_documents(params, lambda name: None)
    assert all(isinstance(d, RampDocument) for d in ready.material_ramps.values())
    assert ready.material_ramps["upper"].to_ramp().to_dict() == (
        presets.PRESETS["lander-oneshad"].to_dict()
    )
    job.check_materials(ready, ["upper", "lower"])
    with pytest.raises(ShadeTableError) as err:
        job.check_materials(ready, ["upper"])
    assert err.value.field == "material_ramps.lower"
    assert "the mesh has no material 'lower' (its materials: 'upper')" in str(err.value)


def test_each_ramp_is_sampled_once_however_many_frames_use_it():
    ramp = Ramp.from_dict(REDS)
    frames = [RenderParams.from_dict({"camera": {"yaw": y}}) for y in (0, 90, 180)]
    ready = job.jobs((ramp, p) for p in frames)
    assert [j.params.camera.yaw for j in ready] == [0, 90, 180]
    assert all(j.table is ready[0].table for j in ready)
    assert ready[0].table.tolist() == ramp.sample().tolist()


def test_target_with_material_ramps_is_a_rule_of_the_request():
    with pytest.raises(ShadeTableError) as err:
        validate(
            RenderRequest,
            {"mesh": "torus", "target": True, "material_ramps": {"upper": "lander-oneshad"}},
        )
    assert err.value.field == "material_ramps"
    assert "give target or material_ramps, not both" in str(err.value)


@pytest.fixture(scope="module")
def no_renderer(tmp_path_factory):
    from tests.fixtures_server import LiveServer

    server = LiveServer(tmp_path_factory.mktemp("no-renderer"), renderer=False).start()
    yield server
    server.close()


def test_rules_are_answered_without_the_render_process(no_renderer):
    """The server here has no render process: a request that gets as far as rendering is 503,
    so each 4xx below was decided before the job was queued."""
    url = no_renderer.url + "api/render"
    assert httpx.post(url, json={"mesh": "torus", "size": 32}).status_code == 503
    both = {"mesh": "torus", "target": True, "material_ramps": {"upper": "lander-oneshad"}}
    r = httpx.post(url, json=both)
    assert r.status_code == 422, r.text
    assert r.json()["error"]["field"] == "material_ramps"
    assert "not both" in r.json()["error"]["message"]
    r = httpx.post(url, json={"mesh": "torus", "material_ramps": {"nope": "lander-oneshad"}})
    assert r.status_code == 422 and r.json()["error"]["field"] == "material_ramps.nope", r.text
    r = httpx.post(url, json={"mesh": "torus", "material_ramps": {"x": "no-such-ramp"}})
    assert r.status_code == 404 and r.json()["error"]["field"] == "material_ramps.x", r.text
    r = httpx.post(url, json={"mesh": "torus", "ramp": "no-such-ramp"})
    assert r.status_code == 404 and r.json()["error"]["field"] == "ramp", r.text
    r = httpx.post(
        no_renderer.url + "api/render/sheet",
        json={"mesh": "torus", "ramps": ["lander-oneshad", "gone"]},
    )
    assert r.status_code == 404 and r.json()["error"]["field"] == "ramps[1]", r.text


def test_cli_material_ramps_name_ramp_files(tmp_path, capsys):
    from PIL import Image

    from server.cli import main

    (tmp_path / "reds.json").write_text(json.dumps(REDS))
    body = {
        "mesh": "torus",
        "size": [48, 48],
        "material_ramps": {"default": str(tmp_path / "reds.json")},
    }
    (tmp_path / "render.json").write_text(json.dumps(body))
    assert (
        main(
            ["render", "--params", str(tmp_path / "render.json"), "-o", str(tmp_path / "out"), "-q"]
        )
        == 0
    )
    image = Image.open(tmp_path / "out" / "torus.png").convert("RGB")
    # the torus is drawn with the reds: its centre row holds red texels and no grey ones
    row = [image.getpixel((x, 24)) for x in range(48)]
    assert any(r > 150 and g < 40 and b < 40 for r, g, b in row), row
