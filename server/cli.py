"""The ``shade-table`` command: serve the editor, export and convert ramps, batch-render meshes.

Every error is one line on stderr and a non-zero exit (2 for bad input, 1 when some files of a
batch failed); no tracebacks for anything a user can cause.
"""

import argparse
import json
import sys
from pathlib import Path

from renderer.errors import ShadeTableError
from renderer.ramp.model import Ramp
from renderer.ramp.resolve import DEFAULT_RAMP, resolve
from renderer.render import engines
from renderer.render.params import RenderParams
from server.cli_flags import add_render_flags, apply_render_flags, flag_for

EXIT_BAD_INPUT = 2
EXIT_PARTIAL = 1


def _ramp_file(spec: str) -> Ramp:
    """The CLI's lookup for a name no preset has: a ramp file in any readable format (by
    extension)."""
    from renderer import formats
    from renderer.ramp import presets

    path = Path(spec)
    if path.exists():
        return formats.read(_read_bytes(path), filename=path)
    if path.suffix:
        raise ShadeTableError(f"no such file: {spec}", "RAMP")
    return presets.get_preset(spec)  # raises, listing the preset names


def load_ramp(spec: object, field: str = "RAMP") -> Ramp:
    """A preset name, a ramp file, or (from --params) an inline document."""
    return resolve(spec, _ramp_file, field)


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
    """``-O height=8 -O encoding=linear`` -> {"height": "8", "encoding": "linear"}: text, as
    a query string sends it; the format's specs type and check it (``formats.resolve``)."""
    options = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ShadeTableError(f"expected KEY=VALUE, got {pair!r}", "-O")
        options[key] = value
    return options


def formats_help(width: int = 100) -> str:
    """``export --help``'s list of formats and their options, from the registry."""
    import textwrap

    from renderer import formats

    lines = ["formats (-f) and their options (-O KEY=VALUE; every format also takes -w/--width):"]
    for name, fmt in formats.FORMATS.items():
        lines += textwrap.wrap(
            fmt.description, width, initial_indent=f"  {name:<8} ", subsequent_indent=" " * 11
        )
        for spec in fmt.options.values():
            lines += textwrap.wrap(
                spec.help_text(), width, initial_indent=" " * 11, subsequent_indent=" " * 15
            )
    return "\n".join(lines)


def cmd_export(args) -> int:
    from renderer import formats

    options = _options(args.option)
    if args.width is not None:
        options["width"] = args.width
    if args.format == "atlas":
        from renderer.formats import atlas

        ramps = [load_ramp(spec) for spec in args.ramp]
        _write_output(atlas.write_atlas(ramps, **options), args.output)
        return 0
    if len(args.ramp) > 1:
        raise ShadeTableError(
            f"give one ramp for -f {args.format} (several only for -f atlas)", "RAMP"
        )
    ramp = load_ramp(args.ramp[0])
    if args.target is not None:
        options["target"] = args.target
    _write_output(formats.write(ramp, args.format, **options), args.output)
    return 0


def cmd_convert(args) -> int:
    from renderer import formats

    target = formats.format_for_path(args.output) if args.target is None else args.target
    ramp = formats.read(_read_bytes(Path(args.input)), args.source, filename=args.input)
    options = _options(args.option)
    if args.width is not None:
        options["width"] = args.width
    _write_output(formats.write(ramp, target, **options), args.output)
    return 0


def cmd_presets(args) -> int:
    from renderer.ramp import presets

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
    from renderer.render import cost, job, params

    request = apply_render_flags(args, _read_params(args.params) if args.params else {})
    meshes = args.meshes or ([request["mesh"]] if isinstance(request.get("mesh"), str) else [])
    if not meshes:
        raise ShadeTableError("give mesh files or built-in names, or a mesh in --params", "MESH")
    ramp_spec = args.ramp if args.ramp is not None else request.get("ramp", DEFAULT_RAMP)
    if request.get("ramp_id") is not None:
        raise ShadeTableError(
            "ramp_id names a saved ramp on a server; give --ramp instead", "ramp_id"
        )
    # The API's own request model checks it, so a file that the API refuses is refused here in
    # the same words; mesh and ramp are the CLI's own.
    try:
        body = params.validate(
            params.RenderRequest, {**request, "mesh": meshes[0], "ramp": None, "ramp_id": None}
        )
    except ShadeTableError as exc:
        exc.field = flag_for(args, exc.field) or exc.field
        raise
    render_params = job.with_material_documents(body.params(), _ramp_file)
    cost.check(render_params, cost.RenderLimits())
    ramp = load_ramp(ramp_spec, "ramp" if args.ramp is None else "RAMP")
    with tqdm(total=len(meshes), unit="mesh", disable=args.quiet or None) as bar:

        def progress(done, total, item):
            bar.set_postfix_str(item.path.name, refresh=False)
            bar.update(1)

        results = batch.render_files(meshes, ramp, render_params, Path(args.output), progress)
    failed = [r for r in results if r.error]
    for r in failed:
        print(f"error: {r.path}: {r.error}", file=sys.stderr)
    ok = len(results) - len(failed)
    print(f"rendered {ok} of {len(results)} meshes to {args.output}", file=sys.stderr)
    return EXIT_PARTIAL if failed else 0


def _read_params(path: str) -> dict:
    """A render request body, as ``POST /api/render`` takes it, from a file or - (stdin)."""
    text = sys.stdin.read() if path == "-" else _read_bytes(Path(path)).decode("utf-8", "replace")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ShadeTableError(
            f"not valid JSON: {exc.msg} at line {exc.lineno}", "--params"
        ) from None
    if not isinstance(doc, dict):
        raise ShadeTableError("must hold a JSON object (a render request body)", "--params")
    return doc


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

    p = sub.add_parser(
        "export",
        help="write a ramp (file or preset name) in a format",
        description="Write a ramp (a file or a preset name) in a format.",
        epilog=formats_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "ramp",
        metavar="RAMP",
        nargs="+",
        help="ramp file (.json, .shd, .ggr, ...) or preset; several for -f atlas",
    )
    p.add_argument("-f", "--format", required=True, help="output format: one of those listed below")
    p.add_argument("-o", "--output", required=True, help="output file, or - for stdout")
    p.add_argument("-w", "--width", type=int, help="resample to this many texels")
    p.add_argument(
        "-O",
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="format option, e.g. height=8 or encoding=linear (listed below)",
    )
    p.add_argument(
        "--target",
        help=f"-f bundle: the engine ({', '.join(engines.BUNDLE_NAMES)}); the same as "
        "-O target=...",
    )
    p.set_defaults(func=cmd_export)

    p = sub.add_parser(
        "convert",
        help="convert a ramp file; formats from the extensions",
        description="Convert a ramp file; the formats come from the file names' endings "
        "(or --from / --to). The formats and their options: shade-table export --help.",
    )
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

    p = sub.add_parser(
        "render",
        help="batch-render mesh files with a ramp to PNGs",
        description="Render each MESH (a file, or a built-in name such as "
        "torus) to DIR/<name>.png. --params takes the JSON body of POST "
        "/api/render; each flag below sets one of its fields on top.",
    )
    p.add_argument(
        "meshes",
        nargs="*",
        metavar="MESH",
        help="mesh files or built-in names (default: the mesh in --params)",
    )
    p.add_argument("--params", metavar="JSON", help="a render request body file (- for stdin)")
    p.add_argument(
        "--ramp",
        help=f"ramp file or preset name (default: the ramp in --params, else {DEFAULT_RAMP})",
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    add_render_flags(p, RenderParams)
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
