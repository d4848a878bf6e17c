"""What a client sees: render timings over real HTTP against a running server, beside pyrender.

    .venv/bin/python bench/bench_http.py [--repeats N] [--quick] [--json out.json]

Starts its own server (SQLite, a temporary data folder, loopback), uploads UV spheres of 20k and
330k triangles (binary PLY) and measures, at 512², the wall time of a whole request (send,
render, encode, receive), median of --repeats:

  ramp      ramp-only: the last request with a different ramp (an artist dragging a stop)
  colour    composite-only: the last request with a different background colour
  draft     an orbit frame during a drag: camera nudged, "quality": "draft" (the 330k sphere's
            from its simplified copy: the bench waits for the server to make it first)
  drag      the editor's drag frame: the same draft at half the resolution (drawn at 256²,
            which the editor shows scaled up to its 512² preview)
  orbit     the full frame on release: camera nudged, full quality
  pyrender  pyrender 0.1.45's render call alone (no HTTP, no encode), same mesh and size, in
            the same run (bench/bench_render.py's child process), run before and after the
            server's part: the lower of its two medians

then a 1M-triangle binary STL (upload + first preview against trimesh.load of the same file)
and N concurrent clients at 256² (renders per second, the statuses they got, and how many of
the machine's cores were busy), with one server process and with two (--workers 2). The
clients are bench/loadgen.py's: one socket each, next to no CPU of their own. --server URL
runs only the clients, against a server you started (another checkout's, say).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import struct
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench import loadgen  # noqa: E402
from bench.bench_render import fmt_load, machine, run_pyrender, sphere  # noqa: E402
from renderer.mesh.draft import needs_draft  # noqa: E402
from tests.fixtures_server import LiveServer  # noqa: E402

RAMPS = [
    {"stops": [{"position": 0, "color": "#404060"}, {"position": 0.375, "color": "#ffffff"}]},
    {"stops": [{"position": 0, "color": "#602020"}, {"position": 0.5, "color": "#ffe0b0"}]},
]
MESHES = ("20k", "330k")


def ply_bytes(mesh) -> bytes:
    """Binary little-endian PLY of a Mesh (positions and triangles)."""
    v = np.ascontiguousarray(mesh.positions, dtype="<f4")
    f = np.empty(len(mesh.indices), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    f["n"], f["i"] = 3, mesh.indices
    head = (
        f"ply\nformat binary_little_endian 1.0\nelement vertex {len(v)}\n"
        "property float x\nproperty float y\nproperty float z\n"
        f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    return head.encode() + v.tobytes() + f.tobytes()


def stl_bytes(mesh) -> bytes:
    tri = mesh.positions[mesh.indices].astype("<f4")
    rec = np.zeros(len(tri), dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = tri
    return b"\0" * 80 + struct.pack("<I", len(tri)) + rec.tobytes()


def timed(fn, repeats: int, warmup: int = 3) -> float:
    """The median of ``repeats`` calls of ``fn(i)``, after ``warmup`` untimed ones (a vCPU of
    this shared machine idle a moment ago runs the first few requests of a kind slower)."""
    for i in range(warmup):
        fn(repeats + i)
    times = []
    for i in range(repeats):
        t = time.perf_counter()
        fn(i)
        times.append((time.perf_counter() - t) * 1000)
    return statistics.median(times)


def request_rows(c, mesh_ids: dict[str, str], repeats: int) -> dict:
    rows = {}
    for name, mesh_id in mesh_ids.items():
        base = {"mesh": mesh_id, "size": [512, 512], "format": "png"}

        def render(change, base=base):
            r = c.post("api/render", json={**base, "ramp": RAMPS[0], **change})
            assert r.status_code == 200, r.text
            return r

        render({})  # upload to the GPU, fill the G-buffer; a big mesh's draft copy starts
        has_copy = needs_draft(sphere(name))
        drawn = draft_copy_answer(c, base, lambda _, h=has_copy: h)["triangles_drawn"]
        row = {
            "ramp": timed(lambda i, render=render: render({"ramp": RAMPS[(i + 1) % 2]}), repeats),
            "colour": timed(
                lambda i, render=render: render({"background": ["#203040", "#ffffff"][i % 2]}),
                repeats,
            ),
            "draft": timed(
                lambda i, render=render: render(
                    {"quality": "draft", "camera": {"yaw": 30 + 0.5 * (i + 1)}}
                ),
                repeats,
            ),
            "drag": timed(
                lambda i, render=render: render(
                    {"quality": "draft", "resolution": 0.5, "camera": {"yaw": 10 + 0.5 * i}}
                ),
                repeats,
            ),
            "orbit": timed(
                lambda i, render=render: render({"camera": {"yaw": 30 - 0.5 * (i + 1)}}), repeats
            ),
            "draft_triangles": drawn,
        }
        timing = render({"ramp": RAMPS[1]}).headers.get("server-timing", "")
        row["server_timing"] = timing
        rows[name] = row
        print(
            f"{name}: "
            + ", ".join(f"{k} {v:.1f} ms" for k, v in row.items() if isinstance(v, float)),
            flush=True,
        )
    return rows


def draft_copy_answer(
    c, base: dict, copied_soon: Callable[[dict], bool], limit_s: float = 60.0
) -> dict:
    """The JSON answer to a 64² draft of ``base``'s mesh once the server's simplified copy of a
    big mesh is drawn (so a benchmark measures drafts with it, not while it is being made),
    or at once when ``copied_soon(answer)`` says none is coming, or after ``limit_s``."""
    deadline = time.monotonic() + limit_s
    while True:
        r = c.post(
            "api/render",
            json={**base, "quality": "draft", "size": [64, 64]},
            headers={"Accept": "application/json"},
        )
        assert r.status_code == 200, r.text
        got = r.json()
        copied = got["triangles_drawn"] < got["mesh"]["triangles"]
        if copied or not copied_soon(got) or time.monotonic() > deadline:
            return got
        time.sleep(0.2)


def big_stl(c, tmp: Path) -> dict:
    import trimesh

    mesh = sphere("1M")
    data = stl_bytes(mesh)
    path = tmp / "big.stl"
    path.write_bytes(data)
    t = time.perf_counter()
    trimesh.load(path)  # its defaults (process=True: merged vertices), as a user calls it
    load_ms = (time.perf_counter() - t) * 1000
    t = time.perf_counter()
    r = c.post("api/meshes", files={"file": ("big.stl", data)})
    assert r.status_code in (200, 201), r.text
    upload_ms = (time.perf_counter() - t) * 1000
    t = time.perf_counter()
    p = c.post("api/render", json={"mesh": r.json()["id"], "size": [512, 512]})
    assert p.status_code == 200, p.text
    preview_ms = (time.perf_counter() - t) * 1000
    out = {
        "triangles": len(mesh.indices),
        "bytes": len(data),
        "upload_ms": upload_ms,
        "first_preview_ms": preview_ms,
        "trimesh_load_ms": load_ms,
    }
    print(
        f"1M STL: upload {upload_ms:.0f} ms + first preview {preview_ms:.0f} ms; "
        f"trimesh.load {load_ms:.0f} ms",
        flush=True,
    )
    return out


def concurrency(url: str, clients: int, per_client: int) -> dict:
    """``clients`` clients at once, each sending ``per_client`` 256² torus renders of its own
    camera (every one a full frame), through bench/loadgen.py's lean client."""
    return loadgen.run(
        url,
        [
            [
                {"mesh": "torus", "size": [256, 256], "camera": {"yaw": k + 0.01 * i}}
                for i in range(per_client)
            ]
            for k in range(clients)
        ],
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--quick", action="store_true", help="20k only, no 1M STL, 10 clients")
    ap.add_argument("--json", type=Path)
    ap.add_argument(
        "--server",
        metavar="URL",
        help="only the concurrent clients, against a server already running at URL (one you "
        "started from another checkout, to compare with the same client)",
    )
    args = ap.parse_args()
    if args.server:
        report = {"concurrency": concurrency(args.server, 10 if args.quick else 50, 4)}
        print_concurrency(report["concurrency"], "the server at " + args.server)
        return 0
    meshes = MESHES[:1] if args.quick else MESHES
    load_before = os.getloadavg()
    report: dict = {}
    # pyrender before and after the server's part, its better median kept: on a shared
    # 2-core machine one sitting of it varies by half, and the ratios must not flatter us
    pyr_repeats = max(3, args.repeats // 3)
    pyr_before, _ = run_pyrender(list(meshes), [512], pyr_repeats)
    with tempfile.TemporaryDirectory(prefix="shade-table-bench-") as tmp:
        server = LiveServer(
            Path(tmp) / "one", max_upload_bytes=256 * 1024 * 1024, max_queue=64
        ).start()
        try:
            with server.client(timeout=300) as c:
                ids = {}
                for name in meshes:
                    r = c.post(
                        "api/meshes",
                        files={"file": (f"sphere-{name}.ply", ply_bytes(sphere(name)))},
                    )
                    assert r.status_code in (200, 201), r.text
                    ids[name] = r.json()["id"]
                report["requests"] = request_rows(c, ids, args.repeats)
                if not args.quick:
                    report["big_stl"] = big_stl(c, Path(tmp))
                report["machine"] = machine(c.get("api/health").json()["gl"])
            clients = 10 if args.quick else 50
            report["concurrency_1"] = concurrency(server.url, clients, 4)
        finally:
            server.stop()
        if not args.quick:
            two = LiveServer(Path(tmp) / "two", max_queue=64, workers=2)
            report["concurrency_2"] = _with_workers(two, clients)
    pyr, why = run_pyrender(list(meshes), [512], pyr_repeats)
    if pyr and pyr_before:
        for key, got in pyr.items():
            if isinstance(got, dict) and isinstance(pyr_before.get(key), dict):
                got["median"] = min(got["median"], pyr_before[key]["median"])
    report["pyrender"] = pyr or {"error": why}
    report["machine"] |= {"loadavg_before": load_before, "loadavg_after": os.getloadavg()}
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    print_table(report)
    return 0


def _with_workers(server: LiveServer, clients: int) -> dict:
    """``--workers 2`` is a uvicorn option, not a setting: start that server by the CLI."""
    import subprocess

    import httpx

    server.data_dir.mkdir(parents=True, exist_ok=True)
    env = server.env
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "server.cli",
            "serve",
            "--host",
            server.host,
            "--port",
            str(server.port),
            "--workers",
            "2",
        ],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                if httpx.get(server.url + "api/health", timeout=2).status_code == 200:
                    break
            except httpx.TransportError:
                time.sleep(0.2)
        server.proc = proc
        return concurrency(server.url, clients, 4)
    finally:
        proc.terminate()
        proc.wait(30)


def print_table(report: dict) -> None:
    m = report["machine"]
    print(
        f"\n{m['cpu']}, {m['cores']} cores, {m['gl_renderer']}; load average before "
        f"{fmt_load(m['loadavg_before'])}, after {fmt_load(m['loadavg_after'])}"
    )
    print(
        "\n| mesh | triangles | ramp-only (ms) | background-only (ms) | draft orbit (ms) | "
        "drawn in a draft | editor drag frame, 256² (ms) | full orbit (ms) | "
        "pyrender render call (ms) | pyrender / ramp-only | pyrender / draft | "
        "pyrender / drag frame | pyrender / full orbit |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, row in report["requests"].items():
        pyr = report["pyrender"].get(f"{name}/512", {}).get("median")

        def ratio(key, pyr=pyr, row=row):
            return f"{pyr / row[key]:.1f}×" if pyr else "n/a"

        tri = len(sphere(name).indices)
        print(
            f"| sphere {name} | {tri:,} | {row['ramp']:.1f} | {row['colour']:.1f} | "
            f"{row['draft']:.1f} | {row['draft_triangles']:,} | {row['drag']:.1f} | "
            f"{row['orbit']:.1f} | {f'{pyr:.1f}' if pyr else 'n/a'} | {ratio('ramp')} | "
            f"{ratio('draft')} | {ratio('drag')} | {ratio('orbit')} |"
        )
    if "big_stl" in report:
        b = report["big_stl"]
        print(
            f"\n1M-triangle binary STL ({b['bytes'] / 2**20:.0f} MiB): upload "
            f"{b['upload_ms']:.0f} ms + first preview {b['first_preview_ms']:.0f} ms = "
            f"{(b['upload_ms'] + b['first_preview_ms']) / b['trimesh_load_ms']:.2f}× "
            f"trimesh.load ({b['trimesh_load_ms']:.0f} ms)"
        )
    for key in ("concurrency_1", "concurrency_2"):
        if key in report:
            print_concurrency(report[key], f"{key[-1]} worker(s)")


def print_concurrency(c: dict, who: str) -> None:
    print(
        f"{c['clients']} clients at 256², {who}: {c['renders_per_s']:.1f} renders/s, statuses "
        f"{c['statuses']}; cores busy {c['cores_busy']:.2f} of {os.cpu_count()} "
        f"(the clients {c['client_cores']:.2f})"
    )


if __name__ == "__main__":
    sys.exit(main())
