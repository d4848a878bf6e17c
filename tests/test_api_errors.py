"""Bad input of every kind gets a 4xx naming the problem; the server keeps serving."""

import pytest

RAMP = {"stops": [{"position": 0, "color": "#000000"}, {"position": 0.5, "color": "#ffffff"}]}
JSON = {"Content-Type": "application/json"}


def _error(r, status):
    assert r.status_code == status, f"{r.status_code}: {r.text}"
    assert r.headers["content-type"] == "application/json"
    err = r.json()["error"]
    assert set(err) == {"code", "message", "field"} and err["message"]
    return err


@pytest.fixture(scope="module")
def client(live_server):
    with live_server.client() as c:
        yield c
        assert c.get("api/health").json()["status"] == "ok"  # still up after all of it


@pytest.mark.parametrize(
    "path",
    [
        "api/ramps/sample",
        "api/ramps",
        "api/render",
        "api/ramps/export?format=png",
        "api/render/sheet",
    ],
)
@pytest.mark.parametrize("body", [b"{", b'{"stops": [', b"\xff\xfe", b"{'a': 1}"])
def test_malformed_json_is_400(client, path, body):
    err = _error(client.post(path, content=body, headers=JSON), 400)
    assert err["code"] == "malformed_json"


@pytest.mark.parametrize(
    "body,status,field",
    [
        (b'{"stops": [{"position": NaN, "color": "#ffffff"}]}', 422, "stops[0].position"),
        (b'{"stops": [{"position": Infinity, "color": "#ffffff"}]}', 422, "stops[0].position"),
        (b'{"stops": [{"position": 0, "color": "#ffffff"}], "width": -3}', 422, "width"),
        (b'{"stops": [{"position": 0, "color": "#ffffff"}], "width": 1e12}', 413, "width"),
        (b'{"stops": [{"position": 0, "color": "#ffffff"}], "width": 2.5}', 422, "width"),
        (b'{"stops": [{"position": 0, "color": "#ffffff"}], "width": "32"}', 422, "width"),
        (b'{"stops": [{"position": 0, "color": 16777215}]}', 422, "stops[0].color"),
        (b'{"stops": [{"position": true, "color": "#ffffff"}]}', 422, "stops[0].position"),
        (b'{"stops": [5]}', 422, "stops[0]"),
        (b'{"stops": {}}', 422, "stops"),
        (b'{"stops": []}', 422, "stops"),
        (
            b'{"stops": [{"position": 0, "color": "#ffffff"}], "color_space": "cmyk"}',
            422,
            "color_space",
        ),
        (b'{"stops": [{"position": 0, "color": "#ffffff"}], "version": 7}', 422, "version"),
        (b'{"stops": [{"position": 0, "color": "#ffffff"}], "mapping": "x"}', 422, "mapping"),
    ],
)
def test_hostile_ramps(client, body, status, field):
    err = _error(client.post("api/ramps/sample", content=body, headers=JSON), status)
    assert err["field"] == field


def test_ten_thousand_stops(client):
    body = {"stops": [{"position": i / 10000, "color": "#808080"} for i in range(10_000)]}
    err = _error(client.post("api/ramps/sample", json=body), 413)
    assert err["field"] == "stops"


def test_oversized_json_body(client):
    big = b'{"stops": [' + b'{"position": 0, "color": "#ffffff"},' * 200_000 + b"]}"
    err = _error(client.post("api/ramps/sample", content=big, headers=JSON), 413)
    assert err["code"] == "too_large"


@pytest.mark.parametrize(
    "extra,status,field",
    [
        ({"size": [100000, 100000]}, 413, "size[0]"),
        ({"size": [-5, 10]}, 422, "size[0]"),
        ({"size": "big"}, 422, "size"),
        ({"camera": {"fov": float("inf")}}, None, "camera.fov"),
        ({"camera": {"yaw": "left"}}, 422, "camera.yaw"),
        ({"camera": "front"}, 422, "camera"),
        ({"light": {"direction": [0, 0, 0]}}, 422, "light.direction"),
        ({"outline": {"crease": {"angle": 500}}}, 422, "outline.crease.angle"),
        ({"background": "#12"}, 422, "background"),
        ({"format": "tiff"}, 415, "format"),
        ({"zoom": 2}, 422, "zoom"),
        (
            {"ramp": {"stops": [{"position": -1, "color": "#ffffff"}]}},
            422,
            "ramp.stops[0].position",
        ),
        (
            {"ramp": {"stops": [{"position": 0, "color": "#ffffff"}], "width": 99999}},
            413,
            "ramp.width",
        ),
        ({"mesh": 5}, 422, "mesh"),
        ({"mesh": "nope"}, 404, "mesh"),
    ],
)
def test_hostile_render_params(client, extra, status, field):
    import json

    body = {"mesh": "sphere", "ramp": RAMP, **extra}
    if status is None:  # JSON Infinity, which a strict encoder refuses to write
        content = json.dumps(body, allow_nan=True).encode()
        status = 422
    else:
        content = json.dumps(body).encode()
    err = _error(client.post("api/render", content=content, headers=JSON), status)
    assert err["field"] == field


def test_missing_and_wrong_types(client):
    err = _error(client.post("api/render", json={"ramp": RAMP}), 422)
    assert err["field"] == "mesh" and err["message"] == "missing"
    err = _error(client.post("api/render", json=[1, 2]), 422)
    assert err["field"] is None and "JSON object" in err["message"]
    _error(client.post("api/ramps/sample", content=b"", headers=JSON), 422)


def test_unknown_paths_and_methods(client):
    err = _error(client.get("api/nothing-here"), 404)
    assert err["code"] == "not_found"
    _error(client.get("api/ramps/does-not-exist"), 404)
    r = client.delete("api/ramps/sample")
    assert 400 <= r.status_code < 500


def test_editor_is_served(client):
    r = client.get("/")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    js = client.get("api.js")
    assert js.status_code == 200 and "javascript" in js.headers["content-type"]
    assert client.get("static/api.js").status_code == 200
    assert client.get("__init__.py").status_code == 404


# Found by fuzzing (schemathesis plus hand-made hostile requests): each was a 500 once.

BIG = "1" + "0" * 400  # a JSON integer past the float range (BIG in a body below)


@pytest.mark.parametrize(
    "path,body,status,code,field",
    [
        # an integer too big for a float: OverflowError in the renderer's number checks
        (
            "api/ramps/sample",
            '{"stops": [{"position": 0, "color": "#ffffff"}], "width": BIG}',
            413,
            "too_large",
            "width",
        ),
        (
            "api/ramps",
            '{"stops": [{"position": BIG, "color": "#ffffff"}]}',
            422,
            "invalid_ramp",
            "stops[0].position",
        ),
        (
            "api/render",
            '{"mesh": "sphere", "camera": {"zoom": BIG}}',
            422,
            "invalid_params",
            "camera.zoom",
        ),
        (
            "api/render",
            '{"mesh": "sphere", "light": {"direction": [BIG, 0, 0]}}',
            422,
            "invalid_params",
            "light.direction[0]",
        ),
        (
            "api/render/turntable",
            '{"mesh": "sphere", "soften": -BIG}',
            422,
            "invalid_params",
            "soften",
        ),
        # a size of Infinity or NaN: int() of it raised
        (
            "api/render",
            '{"mesh": "sphere", "size": [Infinity, 64]}',
            422,
            "invalid_params",
            "size[0]",
        ),
        (
            "api/render/sheet",
            '{"mesh": "sphere", "ramps": ["gooch"], "size": [64, NaN]}',
            422,
            "invalid_params",
            "size[1]",
        ),
        # the sheet's shared camera merged into each view with ** before anyone checked it
        (
            "api/render/sheet",
            '{"mesh": "sphere", "ramps": ["gooch"], "views": [{}], "camera": "front"}',
            422,
            "invalid_params",
            "camera",
        ),
        (
            "api/render/sheet",
            '{"mesh": "sphere", "ramps": ["gooch"], "views": [{"yaw": 1}], "camera": [1, 2]}',
            422,
            "invalid_params",
            "camera",
        ),
        # a lone UTF-16 surrogate: no UTF-8 encoder writes it (database, error body, PNG text)
        (
            "api/ramps",
            '{"stops": [{"position": 0, "color": "#ffffff"}], "name": "\\ud800"}',
            400,
            "malformed_json",
            None,
        ),
        ("api/render", '{"mesh": "\\ud800"}', 400, "malformed_json", None),
        ("api/render", '{"mesh": "sphere", "ramp_id": "\\udbff"}', 400, "malformed_json", None),
        ("api/render", '{"mesh": "sphere", "camera": {"\\udfff": 1}}', 400, "malformed_json", None),
        (
            "api/ramps/export?format=png",
            b'{"stops": [{"position": 0, "color": "#ffffff"}], "name": "\xed\xa0\x80"}',
            400,
            "malformed_json",
            None,
        ),
    ],
)
def test_fuzzed_bodies(client, path, body, status, code, field):
    content = body.replace("BIG", BIG).encode() if isinstance(body, str) else body
    err = _error(client.post(path, content=content, headers=JSON), status)
    assert (err["code"], err["field"]) == (code, field)
    assert client.post("api/ramps/sample", json=RAMP).status_code == 200  # serving on


@pytest.mark.parametrize(
    "query,status,code,field",
    [
        ({"format": "png", "width": "²"}, 422, "invalid_file", "width"),  # "²".isdigit()
        ({"format": "bin", "width": BIG}, 413, "too_large", "width"),
        ({"format": "png", "height": "-" + BIG}, 422, "invalid_file", "height"),
        ({"format": "css", "width": "9" * 5000}, 422, "invalid_file", "width"),  # int() refuses
    ],
)
def test_fuzzed_writer_options(client, query, status, code, field):
    err = _error(client.post("api/ramps/export", params=query, json=RAMP), status)
    assert (err["code"], err["field"]) == (code, field)
    made = client.post("api/ramps", json=RAMP).json()
    fmt = query.pop("format")
    err = _error(client.get(f"api/ramps/{made['id']}/texture.{fmt}", params=query), status)
    assert (err["code"], err["field"]) == (code, field)


@pytest.mark.parametrize("if_match", [b"\xb2", b'W/"\xb2"', b"9" * 5000, b"9" * 20])
def test_fuzzed_if_match(client, if_match):
    made = client.post("api/ramps", json=RAMP).json()
    r = client.put(
        f"api/ramps/{made['id']}",
        json=RAMP,
        headers={"X-Edit-Token": made["edit_token"], "If-Match": if_match},
    )
    assert _error(r, 400)["field"] == "If-Match"


def test_fuzzed_import_with_surrogate(client):
    doc = b'{"name": "\\ud800", "stops": [{"position": 0, "color": "#ffffff"}]}'
    r = client.post("api/ramps/import", files={"file": ("x.json", doc)})
    err = _error(r, 422)
    assert (err["code"], err["field"]) == ("invalid_file", "file")


def test_fuzzed_api_key_bytes(start_server):
    with start_server(api_key="s3cret").client() as c:  # compare_digest refused non-ASCII str
        for key in ["é".encode(), b"\xff\xfe"]:
            r = c.post("api/ramps", json=RAMP, headers={"X-API-Key": key})
            assert _error(r, 401)["field"] == "X-API-Key"
        assert c.post("api/ramps", json=RAMP, headers={"X-API-Key": "s3cret"}).status_code == 201
