"""The editor's input-to-image time in Chromium: a stop drag and an orbit drag on the preview.

    .venv/bin/python bench/bench_editor.py [--seconds S] [--rate HZ] [--mesh NAME ...] [--json out]

Starts its own server (bench_http.py's LiveServer: SQLite, a temporary data folder, loopback) and
Debian's headless Chromium (Playwright), opens the editor at 1280×800 and, for each mesh, drags
with real pointer events at --rate moves a second for --seconds:

  stop   the second stop's handle back and forth along the bar (the preview re-renders the ramp)
  orbit  the preview itself (drafts during the drag, the full frame on release)

Input-to-image: for every preview image shown during the drag, the time from the pointer event
that produced the state it shows (its camera, light and stops) to the first animation frame after
the image decoded (the editor's ``preview-frame`` event). Images whose state no pointer event of
the drag produced (the load's) are left out. Also: frames a second while dragging, and for the
orbit, release to the full-quality frame.

Meshes: ``knot`` (built in, 12k triangles), a corpus file by name (``CesiumMilkTruck.glb``,
``teapot.obj``: read from ../shared/corpus/ok, never copied) and ``sphere-100k`` (a 102k-triangle
UV sphere uploaded as binary PLY, the size of the issue's 110k engine). Default: all three.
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

from bench.bench_http import draft_copy_answer, ply_bytes  # noqa: E402
from bench.bench_render import CORPUS, fmt_load, machine, sphere  # noqa: E402
from renderer.render.params import DRAFT_ABOVE  # noqa: E402
from tests.fixtures_server import LiveServer  # noqa: E402
from tests.fixtures_web import CHROMIUM, CHROMIUM_ARGS  # noqa: E402

VIEWPORT = {"width": 1280, "height": 800}
MESHES = ("knot", "CesiumMilkTruck.glb", "sphere-100k")

# Installed in the page before the editor starts: the state after each pointer move (read after
# the editor's own handlers, in the bubbling phase at the window) and each preview image shown.
TRACE = """
(() => {
  const trace = window.__trace = { inputs: [], frames: [], on: false };
  const key = (stops, camera, light) => JSON.stringify([stops, camera.yaw, camera.pitch,
                                                        light.azimuth, light.elevation]);
  window.__stateKey = () => {
    const s = window.shadeTable.store.get();
    const stops = [...s.ramp.stops].sort((a, b) => a.position - b.position)
      .map(({ position, color }) => ({ position, color }));
    return key(stops, s.view.camera, s.view.light);
  };
  addEventListener('pointermove', (e) => {
    if (trace.on) trace.inputs.push({ t: e.timeStamp, key: window.__stateKey() });
  });
  addEventListener('DOMContentLoaded', () => {
    document.querySelector('#view').addEventListener('preview-frame', (e) => {
      const { body, at, timings } = e.detail;
      if (trace.on) trace.frames.push({ t: at, quality: body.quality ?? 'full', timings,
        key: key(body.ramp.stops, body.camera, body.light) });
    });
  });
})();
"""

SETTLED = (
    "() => window.shadeTable?.settled() && !document.querySelector('#view').hasAttribute('busy')"
)


def percentile(xs: list[float], p: float) -> float:
    xs = sorted(xs)
    k = (len(xs) - 1) * p
    lo, hi = int(k), min(int(k) + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def drag(page, start: tuple[float, float], path, seconds: float, rate: float) -> dict:
    """Press at ``start``, move to ``path(phase)`` (phase 0..1 over the drag) ``rate`` times a
    second for ``seconds``, release; the trace of inputs and frames, in page milliseconds."""
    page.evaluate("() => { Object.assign(window.__trace, {inputs: [], frames: [], on: true}); }")
    page.mouse.move(*start)
    page.mouse.down()
    t0 = time.perf_counter()
    n = 0
    while (elapsed := time.perf_counter() - t0) < seconds:
        page.mouse.move(*path(elapsed / seconds))
        n += 1
        time.sleep(max(0.0, n / rate - (time.perf_counter() - t0)))
    release = page.evaluate("() => performance.now()")
    page.mouse.up()
    page.wait_for_function(SETTLED, timeout=60_000)
    # the final image reaches the screen a frame after the editor has settled
    page.wait_for_function(
        "() => { const f = window.__trace.frames.at(-1);"
        " return f && f.quality === 'full' && f.key === window.__stateKey(); }",
        timeout=60_000,
    )
    trace = page.evaluate("() => { window.__trace.on = false; return window.__trace; }")
    trace["release"] = release
    trace["moves"] = n
    return trace


def _median(xs) -> float | None:
    xs = [x for x in xs if isinstance(x, int | float)]
    return statistics.median(xs) if xs else None


def figures(trace: dict, seconds: float) -> dict:
    first_input = {}
    for i in trace["inputs"]:
        first_input.setdefault(i["key"], i["t"])
    during = [f for f in trace["frames"] if f["t"] <= trace["release"]]
    latencies = [f["t"] - first_input[f["key"]] for f in during if f["key"] in first_input]
    out = {
        "moves": trace["moves"],
        "frames": len(during),
        "frames_per_s": len(during) / seconds,
        "median_ms": statistics.median(latencies) if latencies else None,
        "p90_ms": percentile(latencies, 0.9) if latencies else None,
        "qualities": sorted({f["quality"] for f in during}),
        # the server's own share: its render, and the whole request as it measured it
        "server_render_ms": _median(f["timings"].get("total_ms") for f in during),
        "server_request_ms": _median(f["timings"].get("request_ms") for f in during),
        # where the server's time went (medians of each phase)
        "server_phases_ms": {
            k: _median(f["timings"].get(f"{k}_ms") for f in during)
            for k in ("queue", "geometry", "composite", "readback", "ipc", "encode")
        },
    }
    after = [f for f in trace["frames"] if f["t"] > trace["release"] and f["quality"] == "full"]
    if after:
        out["release_to_full_ms"] = after[-1]["t"] - trace["release"]
    return out


def open_mesh(page, name: str, tmp: Path) -> str:
    """Select (or upload, then select) the mesh; its id."""
    if name == "knot":
        page.locator("#mesh >> select").select_option("knot")
        return "knot"
    if name == "sphere-100k":
        path = tmp / "sphere-100k.ply"
        path.write_bytes(ply_bytes(sphere("100k")))
    else:
        path = CORPUS / "ok" / name
        if not path.exists():
            raise SystemExit(f"{path} not found (the corpus is read from ../shared/corpus)")
    with page.expect_response(
        lambda r: r.url.endswith("/api/meshes") and r.request.method == "POST"
    ) as upload:
        page.set_input_files("#mesh >> input[type=file]", str(path))
    return upload.value.json()["id"]


def _mesh_triangles(page, mesh_id: str) -> int:
    """The mesh's triangles, once the server's simplified copy for drafts is drawn (a mesh over
    DRAFT_ABOVE gets one in the background: the orbit is measured with it, not while it is
    being made beside the drag); a mesh that gets none (a textured one) is waited for no
    longer than 30 s."""
    import httpx

    with httpx.Client(base_url=page.url, timeout=60) as c:
        got = draft_copy_answer(
            c, {"mesh": mesh_id}, lambda got: got["mesh"]["triangles"] > DRAFT_ABOVE, 30.0
        )
    return got["mesh"]["triangles"]


def run(page, meshes, seconds: float, rate: float, tmp: Path) -> dict:
    report = {}
    for name in meshes:
        mesh_id = open_mesh(page, name, tmp)
        page.wait_for_function("id => window.shadeTable.store.get().view.mesh === id", arg=mesh_id)
        page.wait_for_function(SETTLED, timeout=60_000)
        info = page.evaluate("""() => { const v = document.querySelector('#view');
            return { size: [v.image.naturalWidth, v.image.naturalHeight],
                     timings: JSON.parse(v.dataset.timings || '{}') }; }""")
        triangles = _mesh_triangles(page, mesh_id)
        row = {"size": info["size"], "triangles": triangles}
        # A stop drag: the second stop (the white one) over a quarter of the bar and back.
        handle = page.locator("#editor >> .stop").nth(1).bounding_box()
        track = page.locator("#editor >> .track").bounding_box()
        hx, hy = handle["x"] + handle["width"] / 2, handle["y"] + handle["height"] / 2
        span = track["width"] * 0.25

        def stop_path(phase, hx=hx, hy=hy, span=span):
            return hx + span * (1 - abs(1 - 2 * phase)), hy + 3

        row["stop"] = figures(drag(page, (hx, hy), stop_path, seconds, rate), seconds)
        page.keyboard.press("Control+z")  # the stop back where it was
        page.wait_for_function(SETTLED, timeout=60_000)
        # An orbit: across a third of the preview and back, a little up and down.
        box = page.locator("#view").bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2

        def orbit_path(phase, cx=cx, cy=cy, w=box["width"]):
            return cx + w / 3 * (1 - abs(1 - 2 * phase)), cy + 30 * (1 - abs(1 - 2 * phase))

        row["orbit"] = figures(drag(page, (cx, cy), orbit_path, seconds, rate), seconds)
        report[name] = row
    return report


def print_table(report: dict) -> None:
    m = report["machine"]
    print(
        f"\n{m['cpu']}, {m['cores']} cores, {m['gl_renderer']}, Chromium headless "
        f"{m['chromium']}; {m['rate']:.0f} pointer moves/s for {m['seconds']:.0f} s a drag; "
        f"load average before {fmt_load(m['loadavg_before'])}, after "
        f"{fmt_load(m['loadavg_after'])}"
    )
    print(
        "\n| mesh | triangles | preview | drag | input→image median (ms) | p90 (ms) | "
        "frames/s | release → full frame (ms) |"
    )
    print("|---|---:|---:|---|---:|---:|---:|---:|")
    for name, row in report["meshes"].items():
        for kind in ("stop", "orbit"):
            f = row[kind]
            rel = f.get("release_to_full_ms")
            med = f"{f['median_ms']:.0f}" if f["median_ms"] is not None else "n/a"
            p90 = f"{f['p90_ms']:.0f}" if f["p90_ms"] is not None else "n/a"
            tri = f"{row['triangles']:,}" if row.get("triangles") else "?"
            print(
                f"| {name} | {tri} | {row['size'][0]}×{row['size'][1]} | {kind} "
                f"({'/'.join(f['qualities'])}) | {med} | {p90} | {f['frames_per_s']:.1f} | "
                f"{f'{rel:.0f}' if rel is not None and kind == 'orbit' else '—'} |"
            )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=4.0, help="length of each drag")
    ap.add_argument("--rate", type=float, default=60.0, help="pointer moves a second")
    ap.add_argument("--mesh", action="append", help=f"default: {', '.join(MESHES)}")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="shade-table-bench-") as tmp:
        server = LiveServer(Path(tmp) / "data", max_upload_bytes=64 * 1024 * 1024).start()
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
                page = browser.new_context(viewport=VIEWPORT).new_page()
                page.add_init_script(TRACE)
                page.goto(server.url)
                page.wait_for_selector("html[data-ready]")
                page.wait_for_function(SETTLED, timeout=60_000)
                meshes = run(page, args.mesh or MESHES, args.seconds, args.rate, Path(tmp))
                chromium = browser.version
                browser.close()
            gl = server.health["gl"]
        finally:
            server.stop()
    report = {
        "meshes": meshes,
        "machine": machine(gl)
        | {
            "chromium": chromium,
            "rate": args.rate,
            "seconds": args.seconds,
            "loadavg_before": load_before,
            "loadavg_after": os.getloadavg(),
        },
    }
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    print_table(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
