"""One bad value of every kind, sent through the API: every answer is a 4xx in the project's
words that names the field, never pydantic's or Python's sentence (renderer/render/wording.py
is the one table they come from)."""

import json
import typing

import pytest
from pydantic_core.core_schema import ErrorType

from renderer.render import params, wording
from server.routes.ramps import AtlasRequest
from server.schemas import SampleRequest

RAMP = {"stops": [{"position": 0, "color": "#000000"}, {"position": 0.5, "color": "#ffffff"}]}
JSON = {"Content-Type": "application/json"}
#: library wording: none of it may reach a client
LEAKS = (
    "Input should",
    "Value error",
    "validation",
    "<class",
    "Dictionary",
    "tag",
    "Expected",
    "should have",
    "Field required",
    "List should",
    "String should",
    "Traceback",
)

#: values of every JSON kind, each wrong somewhere
BAD_VALUES: list[object] = [
    {"bogus": 1},
    [1, 2, 3],
    "x",
    "",
    -1e9,
    1e300,
    10**40,
    True,
    None,
    1.5,
    "#12345",
]
# pydantic's union branch names would leave the message untouched but vary; what matters is
# that no message carries library wording.
STYLE_VALUES: list[object] = [
    {"kind": "toon"},
    {},
    "toon",
    {"kind": "halftone", "bogus": 1},
    {"kind": "textured", "image": 5},
    {"kind": "textured", "image": "data:image/png;base64,AAAA"},
    {"kind": "matcap", "size": 100000},
    {"kind": "hatching", "spacing": "x"},
    [],
]


def _nested(path: str, value: object) -> dict:
    body: dict = {}
    node = body
    *parents, leaf = path.split(".")
    for name in parents:
        node = node.setdefault(name, {})
    node[leaf] = value
    return body


def _leaf_paths(model) -> list[str]:
    return [path for path, _, inner, _ in params.fields_of(model) if not params.is_model(inner)]


def _check(r, where: str) -> dict:
    assert 400 <= r.status_code < 500, f"{where}: {r.status_code} {r.text[:200]}"
    err = r.json()["error"]
    for leak in LEAKS:
        assert leak not in err["message"], f"{where}: {err['message']!r}"
    return err


@pytest.fixture(scope="module")
def client(live_server):
    with live_server.client() as c:
        yield c
        assert c.get("api/health").json()["status"] == "ok"


def test_every_pydantic_error_type_has_our_words():
    """A row for each type pydantic-core can report, and none of them its sentence."""
    assert set(typing.get_args(ErrorType)) <= set(wording.WORDS)
    ctx = {"max_length": 4, "min_length": 1, "expected": "'a' or 'b'", "tag": "t"}
    for kind in wording.WORDS:
        text = wording.words(kind, ctx, got="'x'", count=9, name="f")
        assert text and not any(leak in text for leak in LEAKS), (kind, text)


@pytest.mark.parametrize(
    "route,model,base",
    [
        ("api/render", params.RenderRequest, {"mesh": "no-such-mesh"}),
        ("api/render/sheet", params.SheetRequest, {"mesh": "no-such-mesh", "ramps": ["gooch"]}),
        ("api/render/turntable", params.TurntableRequest, {"mesh": "no-such-mesh"}),
    ],
)
def test_every_render_field_refused_in_our_words(client, route, model, base):
    """Each field of the request, each wrong kind of value: a 4xx naming it, in words. (A value
    that happens to be valid reaches the unknown mesh: 404, the same check.)"""
    paths = _leaf_paths(model)
    assert "camera.yaw" in paths and "style" in paths and "material_ramps" in paths
    for path in paths:
        values = STYLE_VALUES if path == "style" else BAD_VALUES
        for value in values:
            body = {**base, **_nested(path, value)}
            r = client.post(route, content=json.dumps(body), headers=JSON)
            err = _check(r, f"{route} {path}={value!r}")
            if r.status_code != 404:
                assert err["field"], f"{route} {path}={value!r}: {err}"


def _bodies_with_items():
    """Bad values inside the items of a list: a sheet's views, a ramp's stops, atlas ramps."""
    from renderer.render.params import View

    for name in View.model_fields:
        for value in BAD_VALUES:
            yield (
                "api/render/sheet",
                {"mesh": "no-such-mesh", "ramps": ["gooch"], "views": [{name: value}]},
            )
    stop = {"position": 0, "color": "#000000"}
    for name in stop:
        for value in BAD_VALUES:
            yield "api/ramps/sample", {"stops": [{**stop, name: value}]}
            yield (
                "api/render/sheet",
                {"mesh": "no-such-mesh", "ramps": [{"stops": [{**stop, name: value}]}]},
            )
    for value in BAD_VALUES:
        yield "api/render/sheet", {"mesh": "no-such-mesh", "ramps": [value]}
        yield "api/render", {"mesh": "no-such-mesh", "material_ramps": {"m": value}}
        yield "api/ramps/atlas", {"ramps": [value]}


def test_every_item_field_refused_in_our_words(client):
    for route, body in _bodies_with_items():
        _check(client.post(route, content=json.dumps(body), headers=JSON), f"{route} {body}")


@pytest.mark.parametrize(
    "route,model,base",
    [
        ("api/ramps/sample", SampleRequest, dict(RAMP)),
        ("api/ramps", params.RampDocument, dict(RAMP)),
        ("api/ramps/export?format=png", params.RampDocument, dict(RAMP)),
        ("api/ramps/atlas", AtlasRequest, {"ramps": [RAMP]}),
    ],
)
def test_every_ramp_field_refused_in_our_words(client, route, model, base):
    for path in _leaf_paths(model):
        for value in BAD_VALUES:
            body = {**base, **_nested(path, value)}
            r = client.post(route, content=json.dumps(body), headers=JSON)
            if r.status_code < 400:  # a value that happens to be fine (a name of "x")
                continue
            err = _check(r, f"{route} {path}={value!r}")
            assert err["field"], f"{route} {path}={value!r}: {err}"


@pytest.mark.parametrize(
    "method,path,headers",
    [
        ("GET", "api/ramps/" + "x" * 65, {}),
        ("GET", "api/meshes/" + "x" * 65, {}),
        ("GET", "api/ramps/abc/texture.nope", {}),
        ("PUT", "api/ramps/abc", {"If-Match": "x", "X-Edit-Token": "t"}),
        ("DELETE", "api/ramps/" + "x" * 65, {}),
        ("GET", "api/ramps/export", {}),
        ("POST", "api/ramps/export?format=nope", {}),
        ("POST", "api/render?format=x", {}),
    ],
)
def test_paths_and_headers_in_our_words(client, method, path, headers):
    r = client.request(method, path, content=json.dumps(RAMP), headers={**JSON, **headers})
    _check(r, f"{method} {path}")


@pytest.mark.parametrize(
    "route,body,field",
    [
        ("api/render", {"mesh": "cube", "style": {"kind": "toon"}}, "style"),
        ("api/render", {"mesh": "cube", "style": {}}, "style"),
        ("api/render", {"mesh": "", "size": 8}, "mesh"),
        (
            "api/render",
            {"mesh": "cube", "material_ramps": {str(i): "gooch" for i in range(65)}},
            "material_ramps",
        ),
        ("api/render", {"mesh": "cube", "material_ramps": {"": "gooch"}}, "material_ramps"),
        ("api/render", {"mesh": "cube", "light": {"direction": [0, 0, 0]}}, "light.direction"),
        ("api/render", {"mesh": "cube", "background": "#12"}, "background"),
        ("api/render/sheet", {"mesh": "cube", "ramps": []}, "ramps"),
        ("api/render/sheet", {"mesh": "cube", "ramps": ["gooch"], "views": [{"yaw": "x"}]}, None),
        ("api/render/sheet", {"mesh": "cube", "ramps": ["gooch"], "views": [1]}, "views[0]"),
        ("api/render/turntable", {"mesh": "cube", "frames": 0}, "frames"),
        ("api/render/turntable", {"mesh": "cube", "fps": "x"}, "fps"),
        ("api/ramps/sample", {**RAMP, "width": "x"}, "width"),
        ("api/ramps/sample", {"stops": [{"position": 0, "color": 5}]}, "stops[0].color"),
        ("api/ramps/sample", {**RAMP, "interpolation": "x"}, "interpolation"),
        ("api/ramps/sample", {**RAMP, "name": 5}, "name"),
        ("api/ramps/sample", {**RAMP, "mapping": 5}, "mapping"),
        ("api/ramps/export?format=png", {**RAMP, "version": 2}, "version"),
        ("api/ramps/atlas", {"ramps": []}, "ramps"),
        ("api/ramps/atlas", {"ramps": [RAMP] * 1000}, "ramps"),
        ("api/ramps/atlas", {"ramps": [RAMP], "row_height": "x"}, "row_height"),
        ("api/ramps", {**RAMP, "stops": "x"}, "stops"),
    ],
)
def test_named_cases_in_our_words(client, route, body, field):
    err = _check(client.post(route, content=json.dumps(body), headers=JSON), route)
    if field is not None:
        assert err["field"] == field, err
    else:
        assert err["field"], err


@pytest.mark.parametrize(
    "query,field",
    [
        ("limit=x", "limit"),
        ("limit=0", "limit"),
        ("limit=100000", "limit"),
        ("offset=-1", "offset"),
        ("q=" + "a" * 300, "q"),
        ("q=%00", "q"),
        ("q=a%E2%80%AEb", "q"),
    ],
)
def test_library_query_in_our_words(client, query, field):
    err = _check(client.get(f"api/ramps?{query}"), query)
    assert err["field"] == field


@pytest.mark.parametrize(
    "files,field",
    [
        ({"file": ("", b"{}")}, "file"),  # no file name: a text field, not a file
        ({"other": ("a.json", b"{}")}, "file"),
        ({"file": ("a.json", b"")}, "file"),
    ],
)
@pytest.mark.parametrize("route", ["api/ramps/import", "api/meshes"])
def test_multipart_in_our_words(client, route, files, field):
    err = _check(client.post(route, files=files), f"{route} {files}")
    assert err["field"] == field
