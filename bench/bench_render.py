"""Render timings: shade-table's cel pipeline against pyrender, same meshes, same sizes, same run.

    .venv/bin/python bench/bench_render.py [--quick] [--repeats N] [--json out.json]

For each mesh size (1k, 10k, 100k, 300k triangles; UV spheres) and image size (256², 512²,
1024²) it measures, in milliseconds of wall time including readback to a numpy array:

  first   a render of a mesh the GPU cache hasn't seen (upload + edge extraction + draw)
  ramp    ramp-only: the previous request with a different ramp, the editor's hot path (an
          artist dragging a stop): only the 1D table is rewritten and, the G-buffer of that
          (mesh, params) being cached, only the composite pass runs (no geometry)
  colour  composite-only: the previous request with another background colour (or line,
          light, specular or rim colour, or soften): the G-buffer stays, only the composite
          pass runs, as for a ramp change
  draft   the camera nudged with quality "draft" (no MSAA or supersampling): an orbit frame
  redraw  the cached mesh with the camera nudged (yaw + 0.01° per repeat): the geometry passes
          into the G-buffer, then the composite; what every ramp change cost before the
          G-buffer (geometry and composite medians are reported separately)
  pyr     pyrender 0.1.45 OffscreenRenderer (PYOPENGL_PLATFORM=egl) drawing the same mesh with
          one directional light and a flat, non-metallic material, scene kept between frames
          (its best case: no re-upload), median of the repeats; pyr_first is its first frame

pyrender runs in a child process because it makes its own EGL context current and would
otherwise change the context under ModernGL. Then the silhouette methods are timed on real
corpus meshes at 512². Each number is the median of --repeats renders.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SPHERES = {"1k": (32, 17), "10k": (100, 51), "100k": (320, 161), "300k": (548, 275)}
#: the sizes the HTTP benchmark (bench_http.py) uses; 2 × segments × (rings − 1) triangles
SPHERES_HTTP = {"20k": (142, 71), "330k": (575, 288), "1M": (1000, 501)}
SIZES = (256, 512, 1024)
CORPUS = Path(os.environ.get("SHADE_TABLE_CORPUS", ROOT.parent / "shared" / "corpus"))


def sphere(name):
    from renderer.mesh import builtins

    seg, rings = (SPHERES | SPHERES_HTTP)[name]
    return builtins.sphere(seg, rings)


def pyrender_child(args):
    os.environ["PYOPENGL_PLATFORM"] = "egl"
    import pyrender
    import trimesh

    out = {}
    for mname in args.meshes:
        m = sphere(mname)
        tm = trimesh.Trimesh(m.positions, m.indices, vertex_normals=m.normals, process=False)
        mat = pyrender.MetallicRoughnessMaterial(
            baseColorFactor=[0.8, 0.6, 0.4, 1.0], metallicFactor=0.0, roughnessFactor=1.0
        )
        for size in args.sizes:
            scene = pyrender.Scene(bg_color=[1, 1, 1, 1], ambient_light=[0.1, 0.1, 0.1])
            scene.add(pyrender.Mesh.from_trimesh(tm, material=mat, smooth=True))
            cam = pyrender.PerspectiveCamera(yfov=np.radians(35))
            pose = np.eye(4)
            pose[2, 3] = 3.4
            scene.add(cam, pose=pose)
            scene.add(pyrender.DirectionalLight(intensity=3.0), pose=pose)
            r = pyrender.OffscreenRenderer(size, size)
            t = time.perf_counter()
            color, _ = r.render(scene)
            first = (time.perf_counter() - t) * 1000
            assert (color != 255).any(), "pyrender drew nothing"
            for _ in range(3):  # untimed, as the HTTP benchmark warms each kind of request
                r.render(scene)
            times = []
            for _ in range(args.repeats):
                t = time.perf_counter()
                r.render(scene)
                times.append((time.perf_counter() - t) * 1000)
            r.delete()
            out[f"{mname}/{size}"] = {"first": first, "median": statistics.median(times)}
    print(json.dumps(out))


def run_pyrender(meshes, sizes, repeats):
    cmd = [
        sys.executable,
        __file__,
        "--pyrender-child",
        "--repeats",
        str(repeats),
        "--meshes",
        *meshes,
        "--sizes",
        *map(str, sizes),
    ]
    p = subprocess.run(
        cmd, capture_output=True, text=True, env=os.environ | {"PYOPENGL_PLATFORM": "egl"}
    )
    if p.returncode != 0:
        return None, p.stderr.strip().splitlines()[-1] if p.stderr else f"exit {p.returncode}"
    return json.loads(p.stdout.strip().splitlines()[-1]), None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="1k and 10k only, 256 and 512")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--pyrender-child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--meshes", nargs="*", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--sizes", nargs="*", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.pyrender_child:
        return pyrender_child(args)

    from renderer.gl.context import create_context, renderer_info
    from renderer.gl.pipeline import CelRenderer
    from renderer.ramp.model import Ramp
    from renderer.render.params import RenderParams

    meshes = ["1k", "10k"] if args.quick else list(SPHERES)
    sizes = (256, 512) if args.quick else SIZES
    load_before = os.getloadavg()
    ctx = create_context()
    info = renderer_info(ctx)
    ramps = [
        Ramp.create([(0, (0.3, 0.3, 0.4)), (0.375, (1, 1, 1))]).sample(),
        Ramp.create([(0, (0.5, 0.2, 0.2)), (0.5, (1, 0.9, 0.7))]).sample(),
    ]
    results = {}
    for mname in meshes:
        mesh = sphere(mname)
        for size in sizes:
            params = RenderParams.from_dict({"size": [size, size]})
            r = CelRenderer(ctx)  # empty cache: the first render uploads
            key = mesh.content_hash()  # as the server does: the mesh store's key
            t = time.perf_counter()
            first = r.render(mesh, key, ramps[0], params)
            first_ms = (time.perf_counter() - t) * 1000
            times, comp = [], []
            for i in range(args.repeats):
                t = time.perf_counter()
                res = r.render(mesh, key, ramps[(i + 1) % 2], params)
                times.append((time.perf_counter() - t) * 1000)
                assert res.info["cache_hit"] and res.info["gbuffer_hit"]
                comp.append(res.timings.composite_ms)
            colour = []
            for i in range(args.repeats):
                bg = RenderParams.from_dict(
                    {"size": [size, size], "background": ["#202830", "#ffffff"][i % 2]}
                )
                t = time.perf_counter()
                res = r.render(mesh, key, ramps[0], bg)
                colour.append((time.perf_counter() - t) * 1000)
                assert i == 0 or res.info["gbuffer_hit"]
            draft = []
            for i in range(args.repeats):
                moved = RenderParams.from_dict(
                    {
                        "size": [size, size],
                        "quality": "draft",
                        "camera": {"yaw": 30 - 0.01 * (i + 1)},
                    }
                )
                t = time.perf_counter()
                res = r.render(mesh, key, ramps[0], moved)
                draft.append((time.perf_counter() - t) * 1000)
                assert not res.info["gbuffer_hit"]
            redraw, geo, rcomp = [], [], []
            for i in range(args.repeats):
                moved = RenderParams.from_dict(
                    {"size": [size, size], "camera": {"yaw": 30 + 0.01 * (i + 1)}}
                )
                t = time.perf_counter()
                res = r.render(mesh, key, ramps[i % 2], moved)
                redraw.append((time.perf_counter() - t) * 1000)
                assert res.info["cache_hit"] and not res.info["gbuffer_hit"]
                geo.append(res.timings.geometry_ms)
                rcomp.append(res.timings.composite_ms)
            row = results[f"{mname}/{size}"] = {
                "triangles": len(mesh.indices),
                "first": first_ms,
                "upload": first.timings.upload_ms,
                "ramp": statistics.median(times),
                "ramp_composite": statistics.median(comp),
                "colour": statistics.median(colour),
                "draft": statistics.median(draft),
                "redraw": statistics.median(redraw),
                "redraw_geometry": statistics.median(geo),
                "redraw_composite": statistics.median(rcomp),
            }
            r.release()
            print(
                f"{mname:>5} {size:>5}  first {first_ms:8.1f} ms  ramp-only "
                f"{row['ramp']:8.1f} ms  colour {row['colour']:8.1f} ms  draft "
                f"{row['draft']:8.1f} ms  redraw {row['redraw']:8.1f} ms "
                f"(geometry {row['redraw_geometry']:.1f} + composite "
                f"{row['redraw_composite']:.1f})",
                flush=True,
            )

    pyr, why = run_pyrender(meshes, sizes, args.repeats)
    if pyr:
        for k, v in pyr.items():
            results[k]["pyr"] = v["median"]
            results[k]["pyr_first"] = v["first"]
    methods = silhouette_costs(ctx, args.repeats, quick=args.quick)
    style_rows = style_costs(ctx, args.repeats)
    report = {
        "machine": machine(info)
        | {"loadavg_before": load_before, "loadavg_after": os.getloadavg()},
        "results": results,
        "pyrender_error": why,
        "silhouettes": methods,
        "styles": style_rows,
    }
    print(json.dumps(report, indent=1))
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    print_table(report)


#: one of each style (issue 10), as a render's ``style`` field
STYLES = {
    "cel": "cel",
    "halftone": "halftone",
    "hatching": "hatching",
    "hatching (texture space)": {"kind": "hatching", "space": "texture"},
    "textured": "textured",
    "matcap": "matcap",
}


def style_costs(ctx, repeats):
    """Each style's composite (ramp-only render: the G-buffer reused) against cel, on the
    10k sphere at 512² with MSAA 4, and the first render of a style (texture upload)."""
    from renderer.gl.pipeline import CelRenderer
    from renderer.ramp.model import Ramp
    from renderer.render.params import RenderParams

    tables = [
        Ramp.create([(0, (0.3, 0.3, 0.4)), (0.375, (1, 1, 1))]).sample(),
        Ramp.create([(0, (0.5, 0.2, 0.2)), (0.5, (1, 0.9, 0.7))]).sample(),
    ]
    mesh = sphere("10k")
    r = CelRenderer(ctx)
    out = {}
    for name, style in STYLES.items():
        params = RenderParams.from_dict({"size": [512, 512], "style": style})
        t = time.perf_counter()
        r.render(mesh, "bench-styles", tables[0], params)
        first = (time.perf_counter() - t) * 1000
        comp = []
        for i in range(repeats):
            res = r.render(mesh, "bench-styles", tables[(i + 1) % 2], params)
            assert res.info["gbuffer_hit"]
            comp.append(res.timings.composite_ms)
        out[name] = {"first": first, "composite": statistics.median(comp)}
    base = out["cel"]["composite"]
    for name, row in out.items():
        row["vs_cel"] = row["composite"] / base
        print(
            f"style {name:>25}: composite {row['composite']:7.1f} ms "
            f"({row['vs_cel']:.2f}× cel), first render {row['first']:7.1f} ms",
            flush=True,
        )
    r.release()
    return out


def silhouette_costs(ctx, repeats, quick=False):
    """Draw time of each silhouette method (and none) on corpus meshes at 512²."""
    from renderer.gl.pipeline import CelRenderer
    from renderer.ramp.model import Ramp

    table = Ramp.create([(0, (0.3, 0.3, 0.4)), (0.375, (1, 1, 1))]).sample()
    out = {}
    names = ["suzanne.obj", "fandisk.obj", "Duck.glb"] if not quick else ["suzanne.obj"]
    meshes = {}
    try:
        from renderer.mesh import load

        for n in names:
            if (CORPUS / "ok" / n).exists():
                meshes[n] = load(CORPUS / "ok" / n)
    except Exception as e:  # the corpus is optional
        print(f"corpus meshes skipped: {e}", file=sys.stderr)
    meshes["sphere 100k"] = sphere("100k") if not quick else sphere("10k")
    from renderer.render.params import RenderParams

    r = CelRenderer(ctx)
    for name, mesh in meshes.items():
        row = {"triangles": len(mesh.indices)}
        for method in ("none", "edges", "hull", "backface"):
            sil = None if method == "none" else {"width": 2, "method": method}

            def params(i, sil=sil):  # a new camera each time: the geometry is redrawn
                return RenderParams.from_dict(
                    {
                        "size": [512, 512],
                        "outline": {"silhouette": sil},
                        "camera": {"yaw": 30 + 0.01 * i},
                    }
                )

            r.render(mesh, None, table, params(0))
            times = []
            for i in range(repeats):
                t = time.perf_counter()
                res = r.render(mesh, None, table, params(i + 1))
                times.append((time.perf_counter() - t) * 1000)
                assert not res.info["gbuffer_hit"]
            row[method] = statistics.median(times)
        out[name] = row
    r.release()
    return out


def machine(info):
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "gl_renderer": info["renderer"],
        "gl_version": info["version"],
        "max_samples": info["max_samples"],
    }


def print_table(report):
    m = report["machine"]
    print(
        f"\nload average before {fmt_load(m['loadavg_before'])}, "
        f"after {fmt_load(m['loadavg_after'])}"
    )
    print(
        "\n| triangles | size | first (ms) | ramp-only (ms) | background-only (ms) | "
        "draft orbit (ms) | redraw (ms) | geometry (ms) | composite (ms) | pyrender (ms) | "
        "pyrender / ramp-only | pyrender first (ms) |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for key, v in report["results"].items():
        _mname, size = key.split("/")
        pyr = v.get("pyr")
        tail = (
            f"{pyr:.1f} | {pyr / v['ramp']:.2f} | {v['pyr_first']:.1f}"
            if pyr
            else "n/a | n/a | n/a"
        )
        print(
            f"| {v['triangles']:,} | {size}² | {v['first']:.1f} | {v['ramp']:.1f} | "
            f"{v['colour']:.1f} | {v['draft']:.1f} | {v['redraw']:.1f} | "
            f"{v['redraw_geometry']:.1f} | {v['redraw_composite']:.1f} | "
            f"{tail} |"
        )
    print("\n| mesh | triangles | no silhouette | edges | hull | backface |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, row in report["silhouettes"].items():
        print(
            f"| {name} | {row['triangles']:,} | {row['none']:.1f} | {row['edges']:.1f} | "
            f"{row['hull']:.1f} | {row['backface']:.1f} |"
        )


def fmt_load(load):
    return " / ".join(f"{x:.2f}" for x in load)


if __name__ == "__main__":
    main()
