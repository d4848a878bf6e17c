"""Render many mesh files with one ramp: ``shade-table render MESH... --ramp RAMP -o DIR``.

Each mesh (a file, or a built-in name) becomes ``OUT/<stem>.png``. A file that can't be loaded
or rendered is reported and skipped; the batch goes on.
"""

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from renderer.errors import ShadeTableError
from renderer.gl.result import Timings
from renderer.ramp.model import Ramp
from renderer.render.job import check_materials, with_target_ramp
from renderer.render.params import RenderParams


@dataclass
class BatchItem:
    """One input's outcome: ``output`` on success, ``error`` (one line) on failure."""

    path: Path
    output: Path | None = None
    error: str | None = None
    code: str | None = None
    triangles: int = 0
    timings: Timings | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.error is None


def _mesh(path: Path):
    """A mesh file, or a built-in mesh by name where no such file exists."""
    from renderer.mesh import builtins, load

    if not path.exists() and path.name == str(path) and path.name in builtins.BUILTINS:
        return builtins.builtin(path.name)
    return load(path)


def render_files(
    paths: Iterable[str | Path],
    ramp: Ramp,
    params: RenderParams | dict | None,
    out_dir: str | Path,
    progress: Callable[[int, int, BatchItem], None] | None = None,
    renderer=None,
) -> list[BatchItem]:
    """Render each mesh file to ``out_dir/<stem>.png``; ``progress(done, total, item)`` after
    each. ``renderer``: a ``CelRenderer`` to reuse (one is created otherwise)."""
    from PIL import Image

    files = [Path(p) for p in paths]
    if not isinstance(params, RenderParams):
        params = RenderParams.from_dict(params)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = ramp.sample()
    params = with_target_ramp(params, ramp)  # the Blender preview reads the ramp's stops
    owned = renderer is None
    ctx = None
    if owned:
        from renderer.gl.context import create_context
        from renderer.gl.pipeline import CelRenderer

        ctx = create_context()
        renderer = CelRenderer(ctx)
    results: list[BatchItem] = []
    used: set[str] = set()
    try:
        for i, path in enumerate(files):
            item = BatchItem(path)
            try:
                mesh = _mesh(path)
                check_materials(params, [m.name for m in mesh.materials])
                item.triangles = len(mesh.indices)
                item.warnings = list(mesh.warnings)
                res = renderer.render(mesh, None, table, params)
                stem = path.stem
                # Two inputs with the same stem (a/x.obj, b/x.stl) must not overwrite each other.
                name, n = stem, 1
                while name in used:
                    n += 1
                    name = f"{stem}-{n}"
                used.add(name)
                target = out / f"{name}.png"
                Image.fromarray(res.image, "RGBA").save(target)
                item.output = target
                item.timings = res.timings
            except ShadeTableError as e:
                item.error, item.code = str(e), e.code
            except OSError as e:
                item.error, item.code = e.strerror or str(e), "io_error"
            except Exception as e:  # a loader or driver failure on one file must not stop the rest
                item.error, item.code = f"{type(e).__name__}: {e}", "render_failed"
            results.append(item)
            if progress is not None:
                progress(i + 1, len(files), item)
    finally:
        if owned:
            renderer.release()
            if ctx is not None:
                ctx.release()
    return results
