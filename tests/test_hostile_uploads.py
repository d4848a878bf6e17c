"""Hostile mesh uploads (issue 8, items 2, 5 and 7): small files that used to cost gigabytes,
a 500 or a leaked traceback. Each is tried twice:

- through ``renderer.mesh.load`` in a child process, its peak memory (VmHWM, reset before
  each file through ``/proc/self/clear_refs``) measured there, so this process stays small;
- through real HTTP against a server with the production limits, the server's own VmHWM
  read from ``/proc/<pid>/status``, then an ordinary render to show it still works.

The files are built in memory by ``tests/hostile_meshes.py``; none is stored in the repo.
"""

import io
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from renderer import formats
from renderer.errors import LimitError, MeshError
from renderer.mesh import MeshLimits, load
from tests.conftest import skip_or_fail
from tests.fixtures_server import ROOT, LiveServer
from tests.hostile_meshes import (
    ATTACKS,
    INTERNAL_PHRASES,
    MALFORMED,
    MiB,
    png,
    ramp_png,
    zip_bomb,
)
from tests.procmem import vm_kib

#: memory a hostile file may add to the process that reads it
MAX_GROWTH_MB = 300
#: refused from headers and JSON: well under this, a loaded machine included
MAX_REFUSAL_S = 1.0

#: attack -> (HTTP status, error class, fragments the message must hold: the element and limit)
REFUSED = {
    "dataless-accessor": (
        413,
        LimitError,
        ["accessor 0", "180,000,000", "zero-filled", "limit of 268,435,456"],
    ),
    "sparse-accessor": (413, LimitError, ["accessor 0", "sparse", "limit of 268,435,456"]),
    "dataless-indices": (413, LimitError, ["accessor 1", "300,000,000", "limit of 268,435,456"]),
    "huge-texture": (
        413,
        LimitError,
        ["material 'm0'", "13,376×13,376", "limit of 67,108,864 pixels"],
    ),
    "polygon-ply": (413, LimitError, ["20,000 faces", "5,060,000 triangles", "limit of 1,000,000"]),
    "polygon-ply-ascii": (413, LimitError, ["20,000 faces", "5,060,000 triangles"]),
    "polygon-off": (413, LimitError, ["20,000 faces", "5,060,000 triangles"]),
    "polygon-obj": (413, LimitError, ["20,000 faces", "5,060,000 triangles"]),
    "cyclic-nodes": (422, MeshError, ["node 0 is its own ancestor", "0 → 1 → 2 → 0"]),
    "sparse-index": (
        422,
        MeshError,
        ["accessor 0: sparse index 0 is 1,000,000,000", "the accessor has 3 elements"],
    ),
    "draco": (422, MeshError, ["Draco", "re-export without Draco compression"]),
    # counted from the node graph before trimesh makes 1,600 copies (it took 11 s and +1.8 GB)
    "instanced-nodes": (
        413,
        LimitError,
        ["1,600 instances", "4,800,000 triangles", "drawn 1,600 times", "limit of 1,000,000"],
    ),
    "many-faces-obj": (413, LimitError, ["1,250,000 triangles", "limit of 1,000,000"]),
}
#: attacks that load, cheaply: attack -> what the result must show
LOADED = {
    # 40 materials, one 4096² image: decoded once, one array shared by all 40
    "shared-texture": {"materials": 40, "textures": 1},
    # tex.png's header says 4 KB, its data inflates to 1 GiB: read in 1 MiB steps, once,
    # found damaged; the model loads without it, with a warning that names it
    "zip-bomb": {"materials": 3, "textures": 0, "warning": "tex.png is damaged"},
    "zip-bomb-60mb-header": {"materials": 3, "textures": 0, "warning": "tex.png is damaged"},
}
assert set(REFUSED) | set(LOADED) == set(ATTACKS)

_CHILD = r"""
import json, sys, time
from renderer import formats
from renderer.errors import ShadeTableError
from renderer.mesh import load

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) // 1024
    raise KeyError(key)

results = {}
for name, path, filename in json.loads(sys.argv[1]):
    data = open(path, "rb").read()
    open("/proc/self/clear_refs", "w").write("5")  # VmHWM := VmRSS
    before = status("VmHWM")
    start = time.monotonic()
    try:
        if name.startswith("ramp"):
            out = {"stops": len(formats.read(data, None, filename=filename).stops)}
        else:
            mesh = load(data, filename)
            out = {"materials": len(mesh.materials), "textures": len(mesh.textures()),
                   "warnings": mesh.warnings}
    except ShadeTableError as exc:
        out = {"error": type(exc).__name__, "message": exc.message}
    out["seconds"] = time.monotonic() - start
    out["growth_mb"] = status("VmHWM") - before
    results[name] = out
print(json.dumps(results))
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, tuple[str, Path]]:
    """attack -> (upload filename, path of the built file)."""
    folder = tmp_path_factory.mktemp("hostile")
    out = {}
    for name, build in [*ATTACKS.items(), ("ramp-strip", ramp_png)]:
        filename, data = build()
        path = folder / f"{name}-{filename}"
        path.write_bytes(data)
        out[name] = (filename, path)
    return out


@pytest.fixture(scope="module")
def loaded(files) -> dict[str, dict]:
    """Every attack through ``load`` in one fresh child process, measured one by one."""
    jobs = [(name, str(path), filename) for name, (filename, path) in files.items()]
    run = subprocess.run(
        [sys.executable, "-c", _CHILD, json.dumps(jobs)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout)


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_refused_by_load_cheaply(loaded, files, name):
    _, error, fragments = REFUSED[name]
    out = loaded[name]
    assert out.get("error") == error.__name__, out
    for fragment in [files[name][0], *fragments]:
        assert fragment in out["message"], (fragment, out["message"])
    assert out["seconds"] < MAX_REFUSAL_S, out
    assert out["growth_mb"] < MAX_GROWTH_MB, out


@pytest.mark.parametrize("name", sorted(LOADED))
def test_loaded_cheaply(loaded, name):
    want, out = LOADED[name], loaded[name]
    assert "error" not in out, out
    assert out["materials"] == want["materials"] and out["textures"] == want["textures"], out
    if "warning" in want:
        assert any(want["warning"] in w for w in out["warnings"]), out["warnings"]
    assert out["growth_mb"] < MAX_GROWTH_MB, out


def test_ramp_strip_decodes_one_row(loaded):
    """A 4096² strip (65 KB) imports from its first row: it cost +0.7 GB decoded whole."""
    out = loaded["ramp-strip"]
    assert out.get("stops") == 1 and out["growth_mb"] < 50, out
    assert out["seconds"] < MAX_REFUSAL_S, out


@pytest.mark.parametrize("mode", ["RGBA", "RGB", "P", "L", "LA", "I;16"])
def test_ramp_first_row_matches_the_whole_image(mode):
    """The one-row decode reads what a whole decode reads, interlaced (decoded whole) or not."""
    from PIL import Image, PngImagePlugin

    rgba = np.zeros((6, 64, 4), np.uint8)
    rgba[0, :40], rgba[0, 40:], rgba[1:] = [255, 0, 0, 255], [0, 0, 255, 255], [9, 9, 9, 255]
    image = Image.fromarray(rgba, "RGBA")
    image = image.convert("L").convert("I;16") if mode == "I;16" else image.convert(mode)
    results = []
    for interlace in (0, 1):
        out = io.BytesIO()
        info = PngImagePlugin.PngInfo()
        info.add_text("Title", "strip")
        image.save(out, "PNG", interlace=interlace, pnginfo=info)
        results.append(formats.read(out.getvalue(), "png"))
    assert results[0].to_dict() == results[1].to_dict()
    assert results[0].name == "strip" and len(results[0].stops) == 2


def test_upload_time_budget():
    """The deadline is checked between steps; past it, a 413 that says so."""
    data = ATTACKS["shared-texture"]()[1]
    with pytest.raises(LimitError, match=r"took longer than 1e-06 s to process"):
        load(data, "slow.glb", limits=MeshLimits(max_load_seconds=1e-6))


def test_zip_member_cap_counts_inflated_bytes():
    """The budget is what members inflate to, not what their headers claim."""
    name, data = zip_bomb(inflated=8 * MiB, declared=4096)
    mesh = load(data, name, limits=MeshLimits(max_bytes=2 * MiB))
    assert any("tex.png is damaged" in w for w in mesh.warnings)
    name, data = zip_bomb(inflated=8 * MiB, declared=8 * MiB)
    with pytest.raises(LimitError, match=r"zip: bomb\.zip: unpacks to 8,388,\d+ bytes"):
        load(data, name, limits=MeshLimits(max_bytes=2 * MiB))


# -- through HTTP --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """A server with the production limits (64 MiB uploads), its own data dir."""
    live = LiveServer(tmp_path_factory.mktemp("hostile-server"), max_upload_bytes=64 * MiB)
    live.start()
    try:
        yield live
    finally:
        live.close()


class _Peak:
    """The server's peak memory over a block: VmHWM reset through clear_refs, or (where the
    kernel refuses) the peak so far less the RSS at the start, which can only overstate."""

    def __init__(self, pid: int):
        self.pid = pid

    def __enter__(self):
        try:
            Path(f"/proc/{self.pid}/clear_refs").write_text("5")
            self.before = vm_kib(self.pid, "VmHWM") // 1024
        except OSError:
            self.before = vm_kib(self.pid, "VmRSS") // 1024
        return self

    def __exit__(self, *exc):
        self.growth_mb = vm_kib(self.pid, "VmHWM") // 1024 - self.before


def _render_ok(client) -> None:
    r = client.post("api/render", json={"mesh": "cube", "size": [64, 64]})
    assert r.status_code == 200 and r.headers["content-type"] == "image/png", r.text[:300]


def _upload(server, filename: str, data: bytes):
    with server.client(timeout=60) as c, _Peak(server.proc.pid) as peak:
        start = time.monotonic()
        r = c.post("api/meshes", files={"file": (filename, data)})
        seconds = time.monotonic() - start
    return r, seconds, peak.growth_mb


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_refused_over_http(server, files, name):
    if not server.renders:
        skip_or_fail(f"the server has no renderer: {server.health.get('gl')}")
    status, _, fragments = REFUSED[name]
    filename, path = files[name]
    data = path.read_bytes()
    times = []
    for _ in range(3):  # the best of three: the machine is shared, one slow try is noise
        r, seconds, growth = _upload(server, filename, data)
        assert r.status_code == status, r.text[:500]
        message = r.json()["error"]["message"]
        for fragment in [filename, *fragments]:
            assert fragment in message, (fragment, message)
        assert r.json()["error"]["field"] == "file"
        assert growth < MAX_GROWTH_MB, f"{name}: the server grew {growth} MB"
        times.append(seconds)
        if seconds < MAX_REFUSAL_S:
            break
    assert min(times) < MAX_REFUSAL_S, f"{name}: {times} s"
    with server.client() as c:
        _render_ok(c)


@pytest.mark.parametrize("name", sorted(LOADED))
def test_loaded_over_http(server, files, name):
    if not server.renders:
        skip_or_fail(f"the server has no renderer: {server.health.get('gl')}")
    filename, path = files[name]
    r, _, growth = _upload(server, filename, path.read_bytes())
    assert r.status_code in (200, 201), r.text[:500]
    body = r.json()
    assert len(body["materials"]) == LOADED[name]["materials"]
    assert growth < MAX_GROWTH_MB, f"{name}: the server grew {growth} MB"
    if name == "shared-texture":
        # the one texture is stored once, deflated: the cache file was 2.7 GB
        npz = list(server.data_dir.rglob(f"meshes/*/{body['id']}.npz"))
        assert len(npz) == 1 and npz[0].stat().st_size < 2 * MiB, npz
    with server.client() as c:
        _render_ok(c)


def test_ramp_import_over_http(server):
    if not server.renders:
        skip_or_fail(f"the server has no renderer: {server.health.get('gl')}")
    filename, data = ramp_png()
    with server.client() as c, _Peak(server.proc.pid) as peak:
        start = time.monotonic()
        r = c.post("api/ramps/import", files={"file": (filename, data)})
        seconds = time.monotonic() - start
    assert r.status_code == 200 and len(r.json()["stops"]) == 1, r.text[:300]
    assert seconds < MAX_REFUSAL_S and peak.growth_mb < 50, (seconds, peak.growth_mb)
    with server.client() as c:
        _render_ok(c)
        # wider than a ramp can be: refused from the header
        r = c.post("api/ramps/import", files={"file": ("wide.png", png(8192, 2, "RGBA"))})
        assert r.status_code == 413 and "8192 texels wide" in r.json()["error"]["message"]


def test_upload_timeout_over_http(start_server):
    slow = start_server(max_upload_bytes=64 * MiB, upload_timeout_s=1e-6)
    with slow.client() as c:
        r = c.post(
            "api/meshes", files={"file": ("tri.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")}
        )
        assert r.status_code == 413
        assert "took longer than 1e-06 s to process" in r.json()["error"]["message"]
        assert c.get("api/health").json()["limits"]["upload_timeout_s"] == 1e-6


# -- messages in words ---------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_malformed_files_are_refused_in_words(name):
    filename, data, fragment = MALFORMED[name]
    with pytest.raises(MeshError) as info:
        load(data, filename)
    message = info.value.message
    assert filename in message and fragment in message, message
    assert not [p for p in INTERNAL_PHRASES if p in message], message


def test_bad_uploads_answer_4xx_in_words(server, corpus):
    uploads = [(p.name, p.read_bytes()) for p in sorted((corpus / "bad").iterdir())]
    uploads += [(filename, data) for filename, data, _ in MALFORMED.values()]
    uploads += [ATTACKS[n]() for n in REFUSED]
    with server.client() as c:
        for filename, data in uploads:
            r = c.post("api/meshes", files={"file": (filename, data)})
            assert 400 <= r.status_code < 500, f"{filename}: {r.status_code} {r.text[:300]}"
            message = r.json()["error"]["message"]
            leaked = [p for p in INTERNAL_PHRASES if p in message]
            assert not leaked, f"{filename}: {message}"
            assert filename in message, message
        assert c.get("api/health").json()["status"] == "ok"
