"""Renders: one image, a ramps × views contact sheet, an animated turntable.

The request bodies are renderer.render.params' models (FastAPI validates them, in the CLI's words);
the handlers check the request's cost, resolve the mesh (in-process LRU, then the .npz cache)
and the ramp (inline, a saved id or a preset name), then await the GL worker. Only the 1D
table changes when only the ramp does: the worker keeps the mesh on the GPU under its content
hash.
"""

import asyncio
import base64
import time
from typing import Annotated, Any

from fastapi import APIRouter, Body, Depends, Header
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, Response
from pydantic import BaseModel, Field

from renderer.errors import LimitError, NotFoundError
from renderer.gl.errors import RenderTimeoutError
from renderer.gl.result import RenderResult, Timings
from renderer.ramp import presets
from renderer.ramp.model import Ramp
from renderer.ramp.resolve import resolve
from renderer.render import compose, cost, job
from renderer.render.params import (
    RenderParams,
    RenderRequest,
    SheetRequest,
    TurntableRequest,
    parts_on,
)
from server.deps import MeshServiceDep, RampStoreDep, RendererDep, SettingsDep
from server.documents import parse_ramp, sampled
from server.jsonbody import JSONRoute, precheck
from server.schemas import RENDER_EXAMPLE, SHEET_EXAMPLE, TURNTABLE_EXAMPLE
from server.settings import Settings

router = APIRouter(prefix="/api/render", tags=["render"], route_class=JSONRoute)

IMAGE_RESPONSES: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "the image (or JSON with Accept: application/json)",
        "content": {"image/png": {}, "image/webp": {}, "image/jpeg": {}, "application/json": {}},
    },
    404: {"description": "unknown mesh or ramp_id"},
    413: {"description": "over a size, sample or frame limit (the message names it)"},
    503: {"description": "render queue full or render timed out (Retry-After)"},
}


def _wants_json(accept: str | None) -> bool:
    return accept is not None and "application/json" in accept and "image/" not in accept


def _ms(t0: float) -> float:
    return round((time.perf_counter() - t0) * 1000.0, 3)


class RenderContext:
    """What every render handler needs, as one dependency: the services, the request's start
    time, and the steps they share (ramp, budget, rendering a list of jobs)."""

    def __init__(
        self,
        settings: SettingsDep,
        renderer: RendererDep,
        meshes: MeshServiceDep,
        store: RampStoreDep,
    ):
        self.t0 = time.perf_counter()
        self.settings = settings
        self.renderer = renderer
        self.meshes = meshes
        self.store = store

    def saved(self, ramp_id: str) -> Ramp | None:
        """A saved ramp by id (the resolver's lookup: a name no preset has), or None."""
        try:
            return parse_ramp(self.store.get(ramp_id).doc)
        except NotFoundError:
            return None

    async def ramp(self, ramp: Any, ramp_id: str | None = None, field: str = "ramp") -> Ramp:
        """Only a saved ramp reads the store (on the thread pool); an inline document or a
        preset is resolved here, without the hop."""
        ref, field = (ramp_id, "ramp_id") if ramp_id is not None else (ramp, field)
        if isinstance(ref, str) and ref not in presets.PRESETS:
            return await run_in_threadpool(resolve, ref, self.saved, field)
        return resolve(ref, field=field)

    def check(self, params: RenderParams, frames: int = 1, what: str = "render") -> None:
        """The whole request's cost against this server's budget, before any work."""
        cost.check(params, self.settings.render_limits(), frames, what)

    def resolve(self, mesh, pairs: list[tuple[Ramp, RenderParams]]) -> list[job.Job]:
        """The request's jobs, resolved before any is queued: every job of a request shares
        its material_ramps, resolved once (saved ids read the store) and checked against the
        mesh's materials; each ramp sampled once."""
        if not pairs:
            return []
        first = job.with_material_documents(pairs[0][1], self.saved)
        job.check_materials(first, [m.name for m in mesh.materials])
        docs = first.material_ramps
        return job.jobs(
            (ramp, params.model_copy(update={"material_ramps": docs}) if docs else params)
            for ramp, params in pairs
        )

    async def render(self, mesh_id: str, pairs: list[tuple[Ramp, RenderParams]]):
        """Render each (ramp, params) of one mesh -> (mesh, results), all of it within the
        render timeout: a sheet or turntable gets one budget, not one a frame."""
        timeout = self.settings.render_timeout_s
        results = []
        try:
            async with asyncio.timeout(timeout):
                mesh, key = await run_in_threadpool(self.meshes.mesh, mesh_id)
                # only material_ramps can read the store: without them no thread-pool hop
                needs_store = bool(pairs and pairs[0][1].material_ramps)
                ready = (
                    await run_in_threadpool(self.resolve, mesh, pairs)
                    if needs_store
                    else self.resolve(mesh, pairs)
                )
                for ready_job in ready:
                    # a draft of a big mesh draws its simplified copy, once one is made
                    drawn, drawn_key = self.meshes.drafts.for_frame(
                        mesh, key, ready_job.params.quality == "draft"
                    )
                    results.append(
                        await self.renderer.render(
                            drawn, drawn_key, ready_job.table, ready_job.params
                        )
                    )
        except TimeoutError:
            raise RenderTimeoutError(
                f"the request took longer than this server's render timeout of {timeout:g} s "
                f"({len(results)} of {len(pairs)} images done)"
            ) from None
        return mesh, results

    def headers(self, results: list[RenderResult], encode_ms: float) -> dict[str, str]:
        """Where the time went, for every render response (the sum over a sheet's or a
        turntable's frames); renders are never cached."""
        total = Timings(
            **{f: sum(getattr(r.timings, f) for r in results) for f in Timings.__dataclass_fields__}
        )
        request_ms = _ms(self.t0)
        return {
            "X-Render-Ms": f"{total.total_ms:.1f}",
            "X-Request-Ms": f"{request_ms:.1f}",
            "Server-Timing": total.server_timing(encode_ms=encode_ms, request_ms=request_ms),
            "Cache-Control": "no-store",
        }

    def response(
        self, data: bytes, media_type: str, results: list[RenderResult], encode_ms: float
    ) -> Response:
        return Response(data, media_type=media_type, headers=self.headers(results, encode_ms))


async def _render_context(
    settings: SettingsDep, renderer: RendererDep, meshes: MeshServiceDep, store: RampStoreDep
) -> RenderContext:
    """An ``async`` factory: FastAPI would build the class itself on its thread pool."""
    return RenderContext(settings, renderer, meshes, store)


Context = Annotated[RenderContext, Depends(_render_context)]


def _n(count: int, noun: str) -> str:
    return f"{count} {noun}{'' if count == 1 else 's'}"


def _count(value: object) -> int | None:
    return len(value) if isinstance(value, list) else None


@precheck(SheetRequest)
def sheet_counts(doc: Any, settings: Settings) -> None:
    """ramps × views against max_sheet_cells, from the raw JSON: before each view and each
    ramp is validated (20,000 views took 4 s of the event loop to be refused)."""
    if not isinstance(doc, dict):
        return
    ramps = _count(doc.get("ramps"))
    views = 1 if doc.get("views") is None else _count(doc.get("views"))
    if ramps is None or views is None:
        return  # not lists: validation says so
    cells = ramps * views
    if cells > settings.max_sheet_cells:
        raise LimitError(
            f"{_n(ramps, 'ramp')} × {_n(views, 'view')} is {cells} cells, over this server's "
            "limit of "
            f"{settings.max_sheet_cells} (max_sheet_cells)",
            "ramps",
        )


@precheck(TurntableRequest)
def turntable_counts(doc: Any, settings: Settings) -> None:
    """frames against max_frames, before the request is validated."""
    frames = doc.get("frames") if isinstance(doc, dict) else None
    if isinstance(frames, int) and not isinstance(frames, bool) and frames > settings.max_frames:
        raise LimitError(
            f"{frames} frames is over this server's limit of {settings.max_frames} (max_frames)",
            "frames",
        )


def sheet_labels(body: SheetRequest, ramps: list[Ramp]) -> tuple[list[str], list[str]] | None:
    if not body.labels:
        return None
    rows = [r.name or f"ramp {i + 1}" for i, r in enumerate(ramps)]
    return rows, [v.label() for v in body.views] if body.views else ["default view"]


def check_sheet_size(
    body: SheetRequest, cell: RenderParams, views: int, labels, settings: Settings
) -> None:
    """The composed sheet (labels and gaps included) against max_request_pixels and the
    largest sheet compose makes, before its first cell is drawn."""
    rows, cols = labels if labels else (None, None)
    width, height, _, _ = compose.sheet_size(len(body.ramps), views, cell.drawn_size, rows, cols)
    pixels = width * height
    for limit, name in (
        (settings.max_request_pixels, "max_request_pixels"),
        (compose.MAX_SHEET_PIXELS, "the largest sheet compose makes"),
    ):
        if pixels > limit:
            raise LimitError(
                f"this sheet would be {width}×{height} = {pixels:,} pixels with its labels and "
                f"gaps, over the limit of {limit:,} ({name}); fewer ramps or views, or a "
                "smaller size",
                "size",
            )


class RenderDefaults(BaseModel):
    request: RenderParams = Field(description="every render field's default")
    parts_on: dict[str, dict] = Field(
        description="the parts that are off by default "
        "(outline.boundary, specular, rim) as they are when on"
    )


@router.get("/defaults", summary="Every render field's default", response_model=RenderDefaults)
def render_defaults() -> dict:
    """The editor starts from these, so no client repeats the server's defaults."""
    return {"request": RenderParams().to_dict(), "parts_on": parts_on()}


@router.post(
    "",
    summary="Render a mesh cel-shaded with a ramp",
    response_class=Response,
    responses=IMAGE_RESPONSES,
)
async def render(
    body: Annotated[
        RenderRequest,
        Body(
            openapi_examples={
                "torus": {"summary": "the documented example", "value": RENDER_EXAMPLE},
                "minimal": {"summary": "only the mesh", "value": {"mesh": "sphere"}},
            }
        ),
    ],
    ctx: Context,
    accept: Annotated[str | None, Header()] = None,
) -> Response:
    params = body.params()
    ctx.check(params)
    ramp = await ctx.ramp(body.ramp, body.ramp_id)
    mesh, [result] = await ctx.render(body.mesh, [(ramp, params)])
    t1 = time.perf_counter()
    data = await run_in_threadpool(compose.encode, result.image, body.format)
    encode_ms = _ms(t1)
    media_type = compose.IMAGE_FORMATS[body.format]
    if _wants_json(accept):
        # base64 and json.dumps of a 4096² image take tens of milliseconds: on the thread pool
        return await run_in_threadpool(
            lambda: JSONResponse(
                {
                    "image": base64.b64encode(data).decode("ascii"),
                    "media_type": media_type,
                    "format": body.format,
                    "size": [int(result.image.shape[1]), int(result.image.shape[0])],
                    "ramp": sampled(ramp),
                    "mesh": {"id": body.mesh, **mesh.stats()},
                    # fewer than the mesh's for a draft drawn from its simplified copy
                    "triangles_drawn": result.info["triangles"],
                    "params": params.to_dict(),
                    # with params.target: the drift from the canonical render (render/targets.py)
                    **({"target": result.info["target"]} if "target" in result.info else {}),
                    "timings": {
                        **result.timings.as_dict(),
                        "encode_ms": encode_ms,
                        "request_ms": _ms(ctx.t0),
                    },
                },
                headers=ctx.headers([result], encode_ms),
            )
        )
    return ctx.response(data, media_type, [result], encode_ms)


@router.post(
    "/sheet",
    summary="Ramps (rows) × views (columns) in one labelled grid",
    response_class=Response,
    responses=IMAGE_RESPONSES,
)
async def render_sheet(
    body: Annotated[
        SheetRequest,
        Body(
            openapi_examples={
                "figure 6": {"summary": "two ramps, two views", "value": SHEET_EXAMPLE}
            }
        ),
    ],
    ctx: Context,
) -> Response:
    # The cells were counted from the raw JSON before validation (sheet_counts, by JSONRoute);
    # the whole sheet's cost, then (its labels are the ramps' names) its composed size, before
    # its first cell is drawn. The views differ only in their cameras, which cost nothing.
    views = body.cell_params()
    ctx.check(views[0], len(body.ramps) * len(views), "sheet")
    ramps = [await ctx.ramp(item, None, f"ramps[{i}]") for i, item in enumerate(body.ramps)]
    labels = sheet_labels(body, ramps)
    check_sheet_size(body, views[0], len(views), labels, ctx.settings)
    _, results = await ctx.render(body.mesh, [(ramp, params) for ramp in ramps for params in views])
    images = [result.image for result in results]
    grid = [images[i : i + len(views)] for i in range(0, len(images), len(views))]
    row_labels, col_labels = labels if labels else (None, None)
    t1 = time.perf_counter()
    image = await run_in_threadpool(compose.contact_sheet, grid, row_labels, col_labels)
    data = await run_in_threadpool(compose.encode, image, body.format)
    return ctx.response(data, compose.IMAGE_FORMATS[body.format], results, _ms(t1))


@router.post(
    "/turntable",
    summary="An animated orbit (WebP or GIF)",
    response_class=Response,
    responses={
        200: {"content": {"image/webp": {}, "image/gif": {}}},
        413: IMAGE_RESPONSES[413],
        503: IMAGE_RESPONSES[503],
    },
)
async def render_turntable(
    body: Annotated[
        TurntableRequest,
        Body(openapi_examples={"knot": {"summary": "24 frames", "value": TURNTABLE_EXAMPLE}}),
    ],
    ctx: Context,
) -> Response:
    # frames were counted from the raw JSON before validation (turntable_counts, by JSONRoute)
    ctx.check(body.params(), body.frames, "turntable")
    frames = body.frame_params()
    ramp = await ctx.ramp(body.ramp, body.ramp_id)
    _, results = await ctx.render(body.mesh, [(ramp, p) for p in frames])
    t1 = time.perf_counter()
    data = await run_in_threadpool(
        compose.animate, [r.image for r in results], body.format, float(body.fps)
    )
    return ctx.response(data, compose.ANIMATION_FORMATS[body.format], results, _ms(t1))
