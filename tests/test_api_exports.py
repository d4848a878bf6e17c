"""The export path through real HTTP (server/routes/ramps.py, the texture URLs of
server/routes/library.py, server/exporting.py): every format and option from the registry,
checked from the specs, costed before any work, written under the deadline."""

import io
import json
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from urllib.parse import quote

import pytest

from renderer import formats
from renderer.formats.options import WIDTH
from tests.procmem import PeakGrowth, tree
from tests.test_api_ramps import TWO_TONE

KINDS = {"int", "float", "choice", "bool", "string"}


def required(name: str) -> dict:
    return {o.name: o.choices[0] for o in formats.FORMATS[name].options.values() if o.required}


def query(name: str, **options) -> str:
    return "&".join(f"{k}={quote(str(v))}" for k, v in {"format": name, **options}.items())


@pytest.fixture(scope="module")
def client(live_server):
    with live_server.client() as c:
        yield c


@pytest.fixture(scope="module")
def saved(client):
    return client.post("api/ramps", json=TWO_TONE).json()["id"]


def test_formats_are_served_typed(client):
    served = {f["name"]: f for f in client.get("api/formats").json()["formats"]}
    assert set(served) == set(formats.FORMATS)
    for name, fmt in formats.FORMATS.items():
        options = served[name]["options"]
        assert [o["name"] for o in options] == ["width", *fmt.options]
        assert all(o["type"] in KINDS and o["description"] for o in options)
        assert served[name]["extensions"] == fmt.extensions()
        assert served[name]["cost"]  # what its memory and work grow with, in words


def test_an_unknown_option_is_422_naming_it(client):
    r = client.post("api/ramps/export?format=png&foo=1", json=TWO_TONE)
    assert r.status_code == 422
    error = r.json()["error"]
    assert error["field"] == "foo" and error["code"] == "invalid_file"
    assert "takes no option 'foo'" in error["message"] and "height" in error["message"]


@pytest.mark.parametrize("name", list(formats.FORMATS))
def test_every_format_exports_by_post_and_by_url(client, saved, name):
    r = client.post(f"api/ramps/export?{query(name, **required(name))}", json=TWO_TONE)
    assert r.status_code == 200, r.text
    ext = formats.FORMATS[name].file_extension(formats.resolve(name, required(name)))
    assert f'filename="lander-two-tone{ext}"' in r.headers["content-disposition"]
    opts = "&".join(f"{k}={v}" for k, v in required(name).items())
    by_url = client.get(f"api/ramps/{saved}/texture.{name}?{opts}")
    assert by_url.status_code == 200 and by_url.content == r.content


@pytest.mark.parametrize(
    "name,spec",
    [(n, s) for n, f in formats.FORMATS.items() for s in (WIDTH, *f.options.values())],
    ids=lambda v: getattr(v, "name", v),
)
def test_every_option_is_checked_naming_it(client, name, spec):
    bad = {"choice": "nope", "bool": "maybe", "string": "x" * 201}.get(spec.kind, "wide")
    r = client.post(
        f"api/ramps/export?{query(name, **{**required(name), spec.name: bad})}", json=TWO_TONE
    )
    assert r.status_code == 422 and r.json()["error"]["field"] == spec.name, r.text
    message = r.json()["error"]["message"]
    if spec.kind == "choice":
        assert all(c in message for c in spec.choices)
    if spec.kind in ("int", "float"):
        assert f"between {spec.lo:g} and {spec.hi:g}" in message


def test_css_selector_is_checked_as_a_selector(client):
    for selector in ("</style><script>alert(1)</script>", "@import url(//x/y.css)", "a{}"):
        r = client.post(f"api/ramps/export?{query('css', selector=selector)}", json=TWO_TONE)
        assert r.status_code == 422 and r.json()["error"]["field"] == "selector"
        assert "CSS selector" in r.json()["error"]["message"]


def test_file_names_lose_control_and_bidi_characters(client):
    doc = {**TWO_TONE, "name": "evil\u202egpj.exe\u2066"}
    for name in ("png", "tam"):
        r = client.post(f"api/ramps/export?format={name}", json=doc)
        assert r.status_code == 200
        header = r.headers["content-disposition"]
        assert "%E2%80%AE" not in header and "%E2%81%A6" not in header
        assert "evilgpj.exe" in header
    members = zipfile.ZipFile(io.BytesIO(r.content)).namelist()
    assert members[0] == "evilgpj.exe.tam.png"


def test_atlas_indexes_every_ramp(client):
    ramps = [{**TWO_TONE, "name": n} for n in ("a-2", "a", "a")]
    r = client.post("api/ramps/atlas", json={"ramps": ramps})
    assert r.status_code == 200
    index = json.loads(zipfile.ZipFile(io.BytesIO(r.content)).read("atlas.json"))
    assert [e["name"] for e in index["ramps"]] == ["a-2", "a", "a-3"] and len(index["v"]) == 3


# --- issue 19's reproductions: 200 within budget, or 413 naming the setting within a second --


def timed(send):
    t0 = time.perf_counter()
    r = send()
    return r, time.perf_counter() - t0


@pytest.mark.parametrize(
    "path,body",
    [
        ("api/ramps/atlas", {"ramps": [TWO_TONE] * 64, "width": 4096, "row_height": 62}),
        ("api/ramps/export?format=matcap&size=4096", TWO_TONE),
        ("api/ramps/export?format=png16&height=4096&width=4096", TWO_TONE),
    ],
    ids=["atlas-64x4096x62", "matcap-4096", "png16-4096x4096"],
)
def test_big_images_are_written_within_budget(live_server, client, path, body):
    """200, and no process of the server (its export processes included) grows 600 MB."""
    export_processes_started(live_server, client)
    with PeakGrowth(live_server.proc.pid) as grew:
        r = client.post(path, json=body)
    assert r.status_code == 200, r.text
    assert grew.kib / 1024 < 600
    assert client.post("api/ramps/export?format=png", json=TWO_TONE).status_code == 200


def export_processes_started(server, client) -> None:
    """After an export, until the server's process tree stops growing: the export processes
    it starts are then in it, for PeakGrowth to measure."""
    client.post("api/ramps/export?format=png", json=TWO_TONE)
    count, deadline = 0, time.monotonic() + 20
    while time.monotonic() < deadline:
        time.sleep(1.0)
        now = len(tree(server.proc.pid))
        if now == count:
            return
        count = now


def test_big_exports_at_once_take_turns(live_server):
    """Three 4096² atlases at once (+3.3 GB before): the export processes write two at a time,
    the third waits its turn within the deadline, every one arrives."""
    body = {"ramps": [TWO_TONE] * 64, "width": 4096, "row_height": 62}

    def send(_):
        with live_server.client() as c:
            return c.post("api/ramps/atlas", json=body).status_code

    with ThreadPoolExecutor(3) as pool:
        assert list(pool.map(send, range(3))) == [200, 200, 200]


def test_the_largest_tonal_art_map_is_written_within_budget(client, saved):
    """Issue 19's runaway (26-54 s of CPU before the tones were filled to their targets):
    ~1 s now, by POST and by texture URL, and declared within the work budget."""
    options = "size=1024&spacing=1&tones=9"
    for send in (
        lambda: client.post(f"api/ramps/export?format=tam&{options}", json=TWO_TONE),
        lambda: client.get(f"api/ramps/{saved}/texture.tam?{options}"),
    ):
        r, seconds = timed(send)
        assert r.status_code == 200 and seconds < 10.0, (r.text[:200], seconds)
        with zipfile.ZipFile(io.BytesIO(r.content)) as z:
            assert (
                json.loads(z.read(next(n for n in z.namelist() if n.endswith(".json"))))["tones"]
                == 9
            )


def test_over_the_byte_budget_is_413_naming_it(start_server):
    server = start_server(max_export_bytes=32 * 1024 * 1024)
    with server.client() as c:
        r, seconds = timed(
            lambda: c.post("api/ramps/export?format=matcap&size=4096", json=TWO_TONE)
        )
        assert r.status_code == 413 and seconds < 1.0
        assert "(max_export_bytes)" in r.json()["error"]["message"]
        assert r.json()["error"]["field"] == "size"
        assert "max_export_bytes" in c.get("api/health").json()["limits"]


def test_an_export_past_its_deadline_is_stopped(start_server):
    """Within the work budget, past export_timeout_s: the process writing it is killed, the
    client gets 503 at the deadline, and the next export is written by a fresh process."""
    server = start_server(export_timeout_s=0.25)
    with server.client() as c:
        assert c.post("api/ramps/export?format=png", json=TWO_TONE).status_code == 200
        r, seconds = timed(  # ~1 s of work
            lambda: c.post("api/ramps/export?format=tam&size=1024&tones=9", json=TWO_TONE)
        )
        assert r.status_code == 503 and r.json()["error"]["code"] == "export_timeout"
        assert "(export_timeout_s)" in r.json()["error"]["message"]
        assert 0.25 <= seconds < 2.5
        r, seconds = timed(lambda: c.post("api/ramps/export?format=shd", json=TWO_TONE))
        assert r.status_code == 200 and seconds < 5.0
