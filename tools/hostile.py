"""Hostile input against a real server: each attack once, measured, then an ordinary render.

    .venv/bin/python tools/hostile.py [--markdown docs/HOSTILE.md]

Starts its own server (SQLite, a temporary data folder, loopback only), sends every attack in
ATTACKS once (bounded: no loops past the list), and for each records the status, the time to
answer, how far the server and its render process peaked above their resident size, and
whether the next client's 64² render still succeeds. Exits 1 if any attack got an answer it
shouldn't (a 5xx, a status outside its expected set, over a second where refusal is the
answer, more than PEAK_BUDGET_MIB of memory, or a broken next render). The test suite runs it
(tests/test_hostile_script.py); docs/HOSTILE.md holds its latest table.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests import hostile_meshes as hm  # noqa: E402 (the attack builders the tests use too)
from tests.fixtures_server import LiveServer  # noqa: E402
from tests.procmem import PeakGrowth  # noqa: E402

PEAK_BUDGET_MIB = 300
REFUSAL_SECONDS = 1.0
CORPUS = Path(os.environ.get("SHADE_TABLE_CORPUS", ROOT.parent / "shared" / "corpus"))
SMALL = {"mesh": "cube", "size": [64, 64], "outline": False, "antialias": "none"}
JSON = {"content-type": "application/json"}


@dataclass
class Attack:
    name: str
    send: Callable  # (httpx.Client) -> httpx.Response
    expect: set[int]  # acceptable statuses
    refusal: bool = True  # a refusal (4xx) must come within REFUSAL_SECONDS
    max_seconds: float | None = None  # an answer of any status must come within this


def _upload(builder, *args):
    def send(c):
        name, data = builder(*args)
        return c.post("api/meshes", files={"file": (name, data)})

    return send


def _post(path, body):
    return lambda c: c.post(
        path, content=body if isinstance(body, bytes) else json.dumps(body).encode(), headers=JSON
    )


def _ramp_import(builder):
    def send(c):
        name, data = builder()
        return c.post("api/ramps/import", files={"file": (name, data)})

    return send


ATTACKS = [
    # renders whose cost is known from the request
    Attack(
        "render 4096² × MSAA 4 × supersample 2",
        _post(
            "api/render",
            {"mesh": "cube", "size": [4096, 4096], "antialias": {"msaa": 4, "supersample": 2}},
        ),
        {413},
    ),
    Attack(
        "render 2048² × supersample 4 × MSAA 16",
        _post(
            "api/render",
            {"mesh": "cube", "size": [2048, 2048], "antialias": {"msaa": 16, "supersample": 4}},
        ),
        {413},
    ),
    Attack(
        "sheet 8 × 8 at 4096²",
        _post(
            "api/render/sheet",
            {
                "mesh": "cube",
                "size": [4096, 4096],
                "ramps": ["gooch"] * 8,
                "views": [{"yaw": 10 * i} for i in range(8)],
            },
        ),
        {413},
    ),
    Attack(
        "turntable 48 frames at 4096²",
        _post("api/render/turntable", {"mesh": "cube", "size": [4096, 4096], "frames": 48}),
        {413},
    ),
    Attack(
        "turntable 361 frames",
        _post("api/render/turntable", {"mesh": "cube", "frames": 361}),
        {413},
    ),
    Attack(
        "size 10^40",
        _post("api/render", b'{"mesh": "cube", "size": [1' + b"0" * 40 + b", 8]}"),
        {413},
    ),
    Attack("size NaN", _post("api/render", b'{"mesh": "cube", "size": [NaN, 8]}'), {422}),
    Attack(
        "unknown nested field",
        _post("api/render", {"mesh": "cube", "outline": {"silhouette": {"widht": 2}}}),
        {422},
    ),
    Attack("lone surrogate", _post("api/render", b'{"mesh": "\\ud800"}'), {400}),
    Attack("body not an object", _post("api/render", b"[1, 2, 3]"), {422}),
    # small uploads that a naive loader turns into gigabytes
    Attack("GLB accessor without data, count 180M", _upload(hm.dataless_accessor), {413}),
    Attack("GLB sparse accessor, count 180M", _upload(hm.sparse_accessor), {413}),
    Attack("GLB index accessor without data, 300M", _upload(hm.dataless_indices), {413}),
    Attack(
        "GLB 40 materials sharing one 4096² PNG",
        _upload(hm.shared_texture),
        {200, 201, 413},
        refusal=False,
    ),
    Attack("PNG texture 13376²", _upload(hm.huge_texture), {200, 201, 413}, refusal=False),
    Attack("cyclic glTF node graph", _upload(hm.cyclic_nodes), {422}),
    # Refused, or taken without the texture (and a warning): either way in bounded time.
    Attack(
        "zip member inflating to 1 GiB, header says 4 KB", _upload(hm.zip_bomb), {200, 201, 413}
    ),
    Attack("PLY of 255-sided faces", _upload(hm.polygon_ply), {413}),
    Attack("OFF of 255-sided faces", _upload(hm.polygon_off), {413}),
    Attack("OBJ of 255-sided faces", _upload(hm.polygon_obj), {413}),
    Attack("4096² PNG as a ramp", _ramp_import(hm.ramp_png), {200, 413, 422}),
    # issue 19: meshes and the render processes
    Attack("GLB: one 3,000-triangle mesh on 1,600 nodes", _upload(hm.instanced_nodes), {413}),
    Attack("GLB sparse index 1e9, 3 elements", _upload(hm.sparse_index_past_count), {422}),
    Attack("GLB with KHR_draco_mesh_compression", _upload(hm.draco), {422}),
    Attack("OBJ of 1.25M faces (over what a render draws)", _upload(hm.many_faces_obj), {413}),
    Attack(
        "128² torus while 8,000 squares draw at 1024²",
        lambda c: _preview_during_huge(c),
        {200},
        max_seconds=5.0,
    ),
]


# --- exports (issue 19): each costed from its options before any work, written under a deadline
RAMP = {
    "name": "toon",
    "stops": [{"position": 0, "color": "#333344"}, {"position": 0.5, "color": "#ffffff"}],
    "interpolation": "constant",
}


def _export(query: str, body: object = RAMP, path: str = "api/ramps/export"):
    return _post(f"{path}?{query}" if query else path, body)


def _warm_exports(c):
    """One export, then time for the export processes to start: the peaks below measure them."""
    r = c.post("api/ramps/export?format=png", json=RAMP)
    time.sleep(4)
    return r


def _saved_texture(query: str):
    def send(c):
        created = c.post("api/ramps", json=RAMP)
        if created.status_code != 201:  # the row shows what refused the ramp
            return created
        return c.get(f"api/ramps/{created.json()['id']}/texture.tam?{query}")

    return send


EXPORT_ATTACKS = [
    Attack("export png (starts the export processes)", _warm_exports, {200}, refusal=False),
    Attack(
        "atlas of 64 ramps, width 4096, row_height 62",
        _export("", {"ramps": [RAMP] * 64, "width": 4096, "row_height": 62}, "api/ramps/atlas"),
        {200, 413},
        refusal=False,
    ),
    Attack(
        "matcap export size 4096", _export("format=matcap&size=4096"), {200, 413}, refusal=False
    ),
    Attack(
        "png16 4096 × 4096",
        _export("format=png16&width=4096&height=4096"),
        {200, 413},
        refusal=False,
    ),
    Attack(
        "tam size 1024, spacing 1, tones 9",
        _export("format=tam&size=1024&spacing=1&tones=9"),
        {200},
        refusal=False,
    ),
    Attack(
        "GET texture.tam size 1024, spacing 1",
        _saved_texture("size=1024&spacing=1&tones=9"),
        {200},
        refusal=False,
    ),
    Attack("export png with an unknown option foo", _export("format=png&foo=1"), {422}),
    Attack(
        "css selector that closes the style element, opens a script",
        _export("format=css&selector=%3C/style%3E%3Cscript%3E"),
        {422},
    ),
]


# --- the request path: counts before items, costs before work (issue 19) ---------------------


def _raw(method, path, body=b"", content_type="application/json"):
    return lambda c: c.request(method, path, content=body, headers={"content-type": content_type})


_FIELD = b'--B\r\nContent-Disposition: form-data; name="f%d"\r\n\r\nx\r\n'
_FIELDS = b"".join(_FIELD % i for i in range(100_000)) + b"--B--\r\n"
ATTACKS += [
    Attack(
        "sheet of 20,000 views (240 KB)",
        _post(
            "api/render/sheet", {"mesh": "cube", "ramps": ["gooch"], "views": [{"yaw": 1}] * 20_000}
        ),
        {413},
    ),
    Attack(
        "sheet of 350,000 views (1.4 MB)",
        _post("api/render/sheet", {"mesh": "cube", "ramps": ["gooch"], "views": [{}] * 350_000}),
        {413},
    ),
    Attack(
        "sheet 8 ramps × 8 views at 1024² (over with labels)",
        _post(
            "api/render/sheet",
            {
                "mesh": "cube",
                "size": [1024, 1024],
                "ramps": ["gooch"] * 8,
                "views": [{"yaw": 10 * i} for i in range(8)],
            },
        ),
        {413},
    ),
    Attack(
        "turntable 121 frames",
        _post("api/render/turntable", {"mesh": "cube", "frames": 121}),
        {413},
    ),
    Attack(
        "material_ramps of 50,000 entries",
        _post(
            "api/render",
            {"mesh": "cube", "material_ramps": {str(i): "gooch" for i in range(50_000)}},
        ),
        {413},
    ),
    Attack(
        "100,000 multipart fields to /api/ramps/import",
        _raw("POST", "api/ramps/import", _FIELDS, "multipart/form-data; boundary=B"),
        {400},
    ),
    Attack(
        "100,000 multipart fields to /api/meshes",
        _raw("POST", "api/meshes", _FIELDS, "multipart/form-data; boundary=B"),
        {400},
    ),
    Attack(
        "import with an empty file name",
        lambda c: c.post("api/ramps/import", files={"file": ("", b"{}")}),
        {422},
    ),
    Attack("search q=%00", lambda c: c.get("api/ramps?q=%00"), {422}),
    Attack("search q=U+202E", lambda c: c.get("api/ramps?q=%E2%80%AE"), {422}),
]


def _preview_during_huge(c):
    """A 128² torus preview sent while another client's huge render draws (the small-frames
    lane answers it): its time is this row's; the huge one is left to finish meanwhile."""
    import threading

    import httpx

    from tests.slow_mesh import squares_obj

    up = c.post("api/meshes", files={"file": ("squares.obj", squares_obj(8000))})
    huge = {"mesh": up.json()["id"], "size": [1024, 1024], "antialias": {"msaa": 4}}
    with httpx.Client(base_url=str(c.base_url), timeout=120) as other:
        drawing = threading.Thread(target=lambda: other.post("api/render", json=huge))
        drawing.start()
        time.sleep(1.0)
        t0 = time.perf_counter()
        r = c.post("api/render", json={"mesh": "torus", "size": [128, 128]})
        r.extensions["preview_s"] = time.perf_counter() - t0
        drawing.join()
    return r


def corpus_attacks() -> list[Attack]:
    """Every file of the corpus's bad/ folder: refused with a 4xx."""
    bad = CORPUS / "bad"
    attacks = []
    for path in sorted(bad.glob("*")) if bad.is_dir() else []:

        def send(c, path=path):
            return c.post("api/meshes", files={"file": (path.name, path.read_bytes())})

        attacks.append(Attack(f"corpus bad/{path.name}", send, {413, 415, 422}))
    return attacks


@dataclass
class Row:
    attack: Attack
    status: int
    seconds: float
    peak_mib: float
    next_render_ok: bool
    message: str

    @property
    def problems(self) -> list[str]:
        out = []
        if self.status not in self.attack.expect:
            out.append(f"status {self.status}, expected {sorted(self.attack.expect)}")
        refused = 400 <= self.status < 500
        if self.attack.refusal and refused and self.seconds > REFUSAL_SECONDS:
            out.append(f"took {self.seconds:.2f} s to refuse")
        if self.attack.max_seconds is not None and self.seconds > self.attack.max_seconds:
            out.append(f"took {self.seconds:.2f} s, over {self.attack.max_seconds:g} s")
        if self.peak_mib > PEAK_BUDGET_MIB:
            out.append(f"server peaked {self.peak_mib:.0f} MiB higher")
        if not self.next_render_ok:
            out.append("the next render failed")
        if any(p in self.message for p in ("Traceback", "axis ", "reshape", "has no attribute")):
            out.append("the message leaks internals")
        return out


def run(server: LiveServer, attacks: list[Attack]) -> list[Row]:
    rows = []
    with server.client(timeout=120) as c:
        for attack in attacks:
            with PeakGrowth(server.proc.pid) as grew:
                t0 = time.perf_counter()
                r = attack.send(c)
                # a row that times one request of several says so (_preview_during_huge)
                seconds = r.extensions.get("preview_s", time.perf_counter() - t0)
            try:
                message = r.json()["error"]["message"]
            except (ValueError, KeyError, TypeError):
                message = ""
            ok = c.post("api/render", json=SMALL).status_code == 200
            rows.append(Row(attack, r.status_code, seconds, grew.kib / 1024, ok, message))
    return rows


def markdown(rows: list[Row]) -> str:
    lines = [
        "| attack | status | time (s) | peak growth (MiB) | next render | answer |",
        "|---|---:|---:|---:|---|---|",
    ]
    for r in rows:
        verdict = "ok" if r.next_render_ok else "FAILED"
        msg = r.message.replace("|", "\\|")
        msg = msg if len(msg) <= 110 else msg[:109] + "…"
        lines.append(
            f"| {r.attack.name} | {r.status} | {r.seconds:.2f} | {r.peak_mib:.0f} | "
            f"{verdict} | {msg} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", type=Path, help="write the table here")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="shade-table-hostile-") as tmp:
        # The default limits, but a 64 MiB upload cap as shipped (the test fixture lowers it).
        server = LiveServer(Path(tmp), max_upload_bytes=64 * 1024 * 1024).start()
        try:
            rows = run(server, ATTACKS + EXPORT_ATTACKS + corpus_attacks())
            alive = server.alive()
        finally:
            server.stop()
    table = markdown(rows)
    print(table)
    if args.markdown:
        text = args.markdown.read_text() if args.markdown.exists() else ""
        start, end = "<!-- hostile:begin -->", "<!-- hostile:end -->"
        if start in text and end in text:
            text = text[: text.index(start) + len(start)] + "\n" + table + text[text.index(end) :]
        else:
            text = f"{text}\n{start}\n{table}{end}\n"
        args.markdown.write_text(text)
    failed = [(r.attack.name, r.problems) for r in rows if r.problems]
    for name, problems in failed:
        print(f"FAIL {name}: {'; '.join(problems)}", file=sys.stderr)
    if not alive:
        print("FAIL the server died", file=sys.stderr)
    return 1 if failed or not alive else 0


if __name__ == "__main__":
    sys.exit(main())
