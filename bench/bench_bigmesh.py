"""A big binary STL, end to end: upload plus first preview over HTTP beside ``trimesh.load``.

    .venv/bin/python bench/bench_bigmesh.py [--size 1M] [--repeats 3] [--json out.json]

In one run, on one file (a UV sphere of about 1M triangles written as binary STL):

  trimesh    ``trimesh.load(path)`` as users call it (process=True: merges the STL's vertices),
             before and after the HTTP part (the mean of the two medians)
  load       ``renderer.mesh.load(path)`` in this process (parse, normals)
  upload     POST /api/meshes to a real server (SQLite, a temporary data folder, loopback)
  preview    the first POST /api/render of that mesh, 512² (feature edges, GPU upload, draw)
  restart    the server stopped and started on the same data folder, then the first preview
             again (the parsed arrays come from the stored .npz, not from the STL)

Each in-process figure is the median of --repeats; the HTTP figures are one upload of a fresh
file each (a second upload of the same bytes is answered from the store).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.bench_http import stl_bytes  # noqa: E402
from bench.bench_render import fmt_load, machine, sphere  # noqa: E402
from tests.fixtures_server import LiveServer  # noqa: E402


def median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1000)
    return statistics.median(times)


def nudged(data: bytes, k: int) -> bytes:
    """The same mesh with a different 80-byte header: new bytes, so a new upload, same work."""
    return f"shade-table bench {k}".encode().ljust(80, b" ") + data[80:]


def http_rows(tmp: Path, data: bytes) -> dict:
    def preview(c, mesh_id):
        t = time.perf_counter()
        r = c.post("api/render", json={"mesh": mesh_id, "size": [512, 512]})
        assert r.status_code == 200, r.text
        return (time.perf_counter() - t) * 1000, r.headers.get("server-timing", "")

    folder = tmp / "server"
    server = LiveServer(folder, max_upload_bytes=256 * 1024 * 1024).start()
    try:
        with server.client(timeout=300) as c:
            c.post("api/render", json={"mesh": "torus", "size": [64, 64]})  # GL up
            t = time.perf_counter()
            r = c.post("api/meshes", files={"file": ("big.stl", nudged(data, 1))})
            assert r.status_code in (200, 201), r.text
            upload_ms = (time.perf_counter() - t) * 1000
            mesh_id = r.json()["id"]
            preview_ms, timing = preview(c, mesh_id)
            info = machine(c.get("api/health").json()["gl"])
    finally:
        server.stop()
    server = LiveServer(folder, max_upload_bytes=256 * 1024 * 1024).start()
    try:
        with server.client(timeout=300) as c:
            restart_ms, restart_timing = preview(c, mesh_id)
    finally:
        server.stop()
    return {
        "upload_ms": upload_ms,
        "first_preview_ms": preview_ms,
        "server_timing": timing,
        "restart_preview_ms": restart_ms,
        "restart_server_timing": restart_timing,
        "machine": info,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="1M", help="a sphere size bench_render knows (1M)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()

    import trimesh

    from renderer.mesh import load

    load_before = os.getloadavg()
    mesh = sphere(args.size)
    data = stl_bytes(mesh)
    with tempfile.TemporaryDirectory(prefix="shade-table-bigmesh-") as tmp:
        path = Path(tmp) / "big.stl"
        path.write_bytes(data)
        report = {"triangles": len(mesh.indices), "bytes": len(data)}
        before = median_ms(lambda: trimesh.load(path), args.repeats)
        report["load_ms"] = median_ms(lambda: load(path), args.repeats)
        report |= http_rows(Path(tmp), data)
        after = median_ms(lambda: trimesh.load(path), args.repeats)
        # a shared machine's load drifts: trimesh is timed on both sides of the HTTP part
        report["trimesh_load_ms"] = (before + after) / 2
        report["trimesh_load_ms_before_after"] = [before, after]
    report["machine"] |= {"loadavg_before": load_before, "loadavg_after": os.getloadavg()}
    total = report["upload_ms"] + report["first_preview_ms"]
    report["upload_plus_preview_over_trimesh"] = total / report["trimesh_load_ms"]
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    m = report["machine"]
    print(
        f"{m['cpu']}, {m['cores']} cores, {m['gl_renderer']}; load average "
        f"{fmt_load(m['loadavg_before'])} before, {fmt_load(m['loadavg_after'])} after"
    )
    print(f"{report['triangles']:,}-triangle binary STL ({report['bytes'] / 1e6:.0f} MB)")
    b, a = report["trimesh_load_ms_before_after"]
    print(
        f"  trimesh.load(path)        {report['trimesh_load_ms']:7.0f} ms   "
        f"({b:.0f} before, {a:.0f} after)"
    )
    print(f"  renderer.mesh.load(path)  {report['load_ms']:7.0f} ms")
    print(f"  upload (HTTP)             {report['upload_ms']:7.0f} ms")
    print(
        f"  first preview (HTTP)      {report['first_preview_ms']:7.0f} ms   "
        f"{report['server_timing']}"
    )
    print(
        f"  upload + first preview    {total:7.0f} ms = "
        f"{report['upload_plus_preview_over_trimesh']:.2f}× trimesh.load"
    )
    print(
        f"  after a restart, preview  {report['restart_preview_ms']:7.0f} ms   "
        f"{report['restart_server_timing']}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
