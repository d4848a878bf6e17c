"""The ``shade-table`` command: serve the editor, export and convert ramps, batch-render meshes.

Every error is one line on stderr and a non-zero exit (2 for bad input, 1 when some files of a
batch failed); no tracebacks for anything a user can cause.
"""

import argparse
import json
import sys
from pathlib import Path

from renderer.errors import ShadeTableError
from renderer.ramp import Ramp

EXIT_BAD_INPUT = 2
EXIT_PARTIAL = 1


def load_ramp(spec: str) -> Ramp:
    """A preset name, or a ramp file in any readable format (by extension)."""
    from renderer import formats, presets

    path = Path(spec)
    if not path.exists():
        if spec in presets.PRESETS:
            return presets.get_preset(spec)
        if path.suffix:
            raise ShadeTableError(f"no such file: {spec}", "RAMP")
        return presets.get_preset(spec)  # raises, listing the preset names
    return formats.read(_read_bytes(path), filename=path)


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise ShadeTableError(f"can't read {path}: {exc.strerror}") from exc


def _write_output(data: bytes, out: str) -> None:
    if out == "-":
        sys.stdout.buffer.write(data)
        return
    try:
        Path(out).write_bytes(data)
    except OSError as exc:
        raise ShadeTableError(f"can't write {out}: {exc.strerror}", "-o") from exc


def _options(pairs: list[str]) -> dict:
    """``-O height=8 -O encoding=linear`` -> {"height": 8, "encoding": "linear"}."""
    options = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ShadeTableError(f"expected KEY=VALUE, got {pair!r}", "-O")
        options[key] = int(value) if value.isdigit() else value
    return options


def cmd_export(args) -> int:
    from renderer import formats

    ramp = load_ramp(args.ramp)
    if args.width:
        ramp = ramp.with_width(args.width)
    _write_output(formats.write(ramp, args.format, **_options(args.option)), args.output)
    return 0


def cmd_convert(args) -> int:
    from renderer import formats

    target = formats.format_for_path(args.output) if args.target is None else args.target
    ramp = formats.read(_read_bytes(Path(args.input)), args.source, filename=args.input)
    if args.width:
        ramp = ramp.with_width(args.width)
    _write_output(formats.write(ramp, target, **_options(args.option)), args.output)
    return 0


def cmd_presets(args) -> int:
    from renderer import presets

    if args.json:
        docs = [{"id": name, **ramp.to_dict()} for name, ramp in presets.PRESETS.items()]
        print(json.dumps(docs, indent=2))
        return 0
    for name in presets.PRESETS:
        print(f"{name:<20} {presets.DESCRIPTIONS[name]}")
    return 0


def cmd_render(args) -> int:
    from tqdm import tqdm

    from renderer import batch
    from renderer.scene import RenderParams

    ramp = load_ramp(args.ramp)
    params = RenderParams.from_dict(_render_request(args))
    with tqdm(total=len(args.meshes), unit="mesh", disable=args.quiet or None) as bar:

        def progress(done, total, item):
            bar.set_postfix_str(item.path.name, refresh=False)
            bar.update(1)

        results = batch.render_files(args.meshes, ramp, params, Path(args.output), progress)
    failed = [r for r in results if r.error]
    for r in failed:
        print(f"error: {r.path}: {r.error}", file=sys.stderr)
    ok = len(results) - len(failed)
    print(f"rendered {ok} of {len(results)} meshes to {args.output}", file=sys.stderr)
    return EXIT_PARTIAL if failed else 0


def _render_request(args) -> dict:
    width, _, height = args.size.partition("x")
    try:
        size = [int(width), int(height or width)]
    except ValueError:
        raise ShadeTableError(f"expected WxH like 512x512, got {args.size!r}", "--size") from None
    request = {
        "size": size,
        "shading": args.shading,
        "mapping": args.mapping,
        "background": args.background,
        "camera": {"yaw": args.yaw, "pitch": args.pitch, "zoom": args.zoom, "fov": args.fov,
                   "projection": "orthographic" if args.ortho else "perspective", "up": args.up},
        "outline": {
            "silhouette": {"width": args.silhouette, "color": args.line_color},
            "crease": {"width": args.crease, "color": args.line_color, "angle": args.crease_angle},
            "material": {"width": args.material_lines, "color": args.line_color},
        },
    }
    if args.light:
        try:
            direction = [float(v) for v in args.light.split(",")]
        except ValueError:
            raise ShadeTableError(f"expected X,Y,Z, got {args.light!r}", "--light") from None
        request["light"] = {"direction": direction}
    return request


def cmd_serve(args) -> int:
    from server.serve import serve

    serve(host=args.host, port=args.port, data_dir=args.data_dir, workers=args.workers)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="shade-table", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("serve", help="start the web editor and the REST API")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000)
    p.add_argument("--data-dir", help="database and blobs (env SHADE_TABLE_DATA_DIR)")
    p.add_argument("--workers", type=int, default=1, help="server processes, one GL context each")
    p.set_defaults(func=cmd_serve)

    p = sub.add_parser("export", help="write a ramp (file or preset name) in a format")
    p.add_argument("ramp", metavar="RAMP", help="ramp file (.json, .shd, .ggr, ...) or preset")
    p.add_argument("-f", "--format", required=True, help="output format, e.g. png, shd, tres")
    p.add_argument("-o", "--output", required=True, help="output file, or - for stdout")
    p.add_argument("-w", "--width", type=int, help="resample to this many texels")
    p.add_argument("-O", "--option", action="append", default=[], metavar="KEY=VALUE",
                   help="format option, e.g. height=8 or encoding=linear")
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("convert", help="convert a ramp file; formats from the extensions")
    p.add_argument("input", metavar="IN")
    p.add_argument("output", metavar="OUT", help="output file, or - with --to")
    p.add_argument("--from", dest="source", help="input format, overriding the extension")
    p.add_argument("--to", dest="target", help="output format, overriding the extension")
    p.add_argument("-w", "--width", type=int, help="resample to this many texels")
    p.add_argument("-O", "--option", action="append", default=[], metavar="KEY=VALUE")
    p.set_defaults(func=cmd_convert)

    p = sub.add_parser("presets", help="list the built-in ramps")
    p.add_argument("--json", action="store_true", help="print the ramp documents")
    p.set_defaults(func=cmd_presets)

    p = sub.add_parser("render", help="batch-render mesh files with a ramp to PNGs")
    p.add_argument("meshes", nargs="+", metavar="MESH")
    p.add_argument("--ramp", default="lander-two-tone", help="ramp file or preset name")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    p.add_argument("--size", default="512x512", help="WxH (default 512x512)")
    p.add_argument("--yaw", type=float, default=30.0)
    p.add_argument("--pitch", type=float, default=20.0)
    p.add_argument("--zoom", type=float, default=1.0)
    p.add_argument("--fov", type=float, default=35.0)
    p.add_argument("--ortho", action="store_true", help="orthographic projection")
    p.add_argument("--up", choices=["auto", "y", "z"], default="auto",
                   help="y (glTF, OBJ) or z (CAD); auto: z for STL, else y")
    p.add_argument("--light", help="view-space light direction X,Y,Z")
    p.add_argument("--shading", choices=["pixel", "vertex"], default="pixel")
    p.add_argument("--mapping", choices=["clamped", "half_lambert"], default="clamped")
    p.add_argument("--background", default="#ffffff", help="hex colour or 'transparent'")
    p.add_argument("--silhouette", type=float, default=2.0, help="line width px (0 = off)")
    p.add_argument("--crease", type=float, default=1.0, help="crease line width px (0 = off)")
    p.add_argument("--crease-angle", type=float, default=40.0, help="degrees")
    p.add_argument("--material-lines", type=float, default=1.0, help="width px (0 = off)")
    p.add_argument("--line-color", default="#000000")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_render)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ShadeTableError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
