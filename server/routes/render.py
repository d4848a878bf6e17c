"""Renders: one image, a ramps × views contact sheet, an animated turntable.

The handlers resolve the mesh (in-process LRU, then the .npz cache), the ramp (inline, a saved
id or a preset name) and the parameters (``RenderParams.from_dict``, so errors match the CLI),
then await the GL worker. Only the 1D table changes when only the ramp does: the worker keeps
the mesh on the GPU under its content hash.
"""

import base64
import time
from dataclasses import replace
from typing import Annotated, Any

from fastapi import APIRouter, Body, Depends, Header
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, Response

from renderer import compose, presets
from renderer.errors import LimitError, ShadeTableError
from renderer.ramp import Ramp, sample
from renderer.scene import RenderParams
from server.deps import MeshServiceDep, RampStoreDep, RendererDep, SettingsDep
from server.documents import parse_ramp, sampled
from server.errors import ApiError, not_found
from server.jsonbody import JSONRoute
from server.schemas import (
    RENDER_EXAMPLE,
    SHEET_EXAMPLE,
    TURNTABLE_EXAMPLE,
    RampDocument,
    RenderRequest,
    SheetRequest,
    TurntableRequest,
)
from server.storage import NotFound

router = APIRouter(prefix="/api/render", tags=["render"], route_class=JSONRoute)

SERVER_KEYS = frozenset({"mesh", "ramp", "ramp_id", "format", "quality"})
SHEET_KEYS = SERVER_KEYS | {"ramps", "views", "labels"}
TURNTABLE_KEYS = SERVER_KEYS | {"frames", "fps"}
DEFAULT_RAMP = "lander-two-tone"
IMAGE_RESPONSES = {
    200: {"description": "the image (or JSON with Accept: application/json)",
          "content": {"image/png": {}, "image/webp": {}, "image/jpeg": {},
                      "application/json": {}}},
    404: {"description": "unknown mesh or ramp_id"},
    503: {"description": "render queue full or render timed out (Retry-After)"},
}


def resolve_ramp(ramp: Any, ramp_id: str | None, store, field: str = "ramp") -> Ramp:
    """An inline document, a preset name, a saved ramp's id, or (neither given) the default."""
    if ramp is not None and ramp_id is not None:
        raise ApiError(422, "invalid_request", "give ramp or ramp_id, not both", "ramp_id")
    if ramp_id is None and isinstance(ramp, str):
        preset = presets.PRESETS.get(ramp)
        if preset is not None:
            return preset
        ramp_id = ramp
    if ramp_id is not None:
        try:
            saved = store.get(ramp_id)
        except NotFound:
            raise not_found("saved ramp or preset", ramp_id,
                            "ramp_id" if field == "ramp" else field) from None
        return parse_ramp(saved.doc)
    if ramp is None:
        return presets.PRESETS[DEFAULT_RAMP]
    if isinstance(ramp, RampDocument):
        ramp = ramp.raw()
    return parse_ramp(ramp, field)


def _wants_json(accept: str | None) -> bool:
    return bool(accept) and "application/json" in accept and "image/" not in accept


def _ms(t0: float) -> float:
    return round((time.perf_counter() - t0) * 1000.0, 3)


class RenderContext:
    """What every render handler needs, as one dependency: the services, the request's start
    time, and the steps they share (ramp, parameters, rendering a list of jobs)."""

    def __init__(self, settings: SettingsDep, renderer: RendererDep, meshes: MeshServiceDep,
                 store: RampStoreDep):
        self.t0 = time.perf_counter()
        self.settings = settings
        self.renderer = renderer
        self.meshes = meshes
        self.store = store

    async def ramp(self, ramp: Any, ramp_id: str | None = None, field: str = "ramp") -> Ramp:
        return await run_in_threadpool(resolve_ramp, ramp, ramp_id, self.store, field)

    def params(self, raw: dict, ignore=SERVER_KEYS) -> RenderParams:
        params = RenderParams.from_dict(raw, ignore=ignore)
        w, h = params.size
        if max(w, h) > self.settings.max_image:
            raise LimitError(f"{max(w, h)} pixels is over this server's limit of "
                             f"{self.settings.max_image}", "size")
        return params

    async def render(self, mesh_id: str, jobs: list[tuple[Ramp, RenderParams]]):
        """Render each (ramp, params) of one mesh -> (mesh, results, worker total ms)."""
        mesh = await run_in_threadpool(self.meshes.mesh, mesh_id)
        key = await run_in_threadpool(self.meshes.content_key, mesh_id, mesh)
        results, total_ms = [], 0.0
        for ramp, params in jobs:
            result, timings = await self.renderer.render(mesh, key, sample(ramp), params)
            total_ms += timings.get("total_ms", 0.0)
            results.append((result, timings))
        return mesh, results, total_ms

    def headers(self, render_ms: float) -> dict[str, str]:
        """Where the time went, for every render response; renders are never cached."""
        return {"X-Render-Ms": f"{render_ms:.1f}", "X-Request-Ms": f"{_ms(self.t0):.1f}",
                "Cache-Control": "no-store"}

    def response(self, data: bytes, media_type: str, render_ms: float) -> Response:
        return Response(data, media_type=media_type, headers=self.headers(render_ms))


Context = Annotated[RenderContext, Depends()]


def _raw(body, default_size: list[int] | None = None) -> dict:
    raw = body.model_dump(exclude_unset=True)
    if default_size is not None:
        raw.setdefault("size", default_size)
    return raw


@router.post("", summary="Render a mesh cel-shaded with a ramp", response_class=Response,
             responses=IMAGE_RESPONSES)
async def render(
    body: Annotated[RenderRequest, Body(openapi_examples={
        "torus": {"summary": "DESIGN §5 example", "value": RENDER_EXAMPLE},
        "minimal": {"summary": "only the mesh", "value": {"mesh": "sphere"}},
    })],
    ctx: Context,
    accept: Annotated[str | None, Header()] = None,
) -> Response:
    raw = _raw(body)
    fmt = compose.image_format(raw.get("format", "png"))
    ramp = await ctx.ramp(body.ramp, body.ramp_id)
    params = ctx.params(raw)
    mesh, [(result, timings)], _ = await ctx.render(body.mesh, [(ramp, params)])
    t1 = time.perf_counter()
    data = await run_in_threadpool(compose.encode, result.image, fmt)
    timings["encode_ms"] = _ms(t1)
    timings["request_ms"] = _ms(ctx.t0)
    render_ms = timings.get("total_ms", 0.0)
    if _wants_json(accept):
        return JSONResponse({
            "image": base64.b64encode(data).decode("ascii"),
            "media_type": compose.IMAGE_FORMATS[fmt],
            "format": fmt,
            "size": [int(result.image.shape[1]), int(result.image.shape[0])],
            "ramp": sampled(ramp),
            "mesh": {"id": body.mesh, **mesh.stats()},
            "timings": timings,
        }, headers=ctx.headers(render_ms))
    return ctx.response(data, compose.IMAGE_FORMATS[fmt], render_ms)


def _camera_label(view: dict) -> str:
    parts = []
    for key in ("yaw", "pitch", "zoom"):
        if key in view:
            parts.append(f"{key} {view[key]:g}" if isinstance(view[key], int | float)
                         else f"{key} {view[key]}")
    return ", ".join(parts) or "default view"


@router.post("/sheet", summary="Ramps (rows) × views (columns) in one labelled grid",
             response_class=Response, responses=IMAGE_RESPONSES)
async def render_sheet(
    body: Annotated[SheetRequest, Body(openapi_examples={
        "figure 6": {"summary": "two ramps, two views", "value": SHEET_EXAMPLE}})],
    ctx: Context,
) -> Response:
    raw = _raw(body, [256, 256])
    fmt = compose.image_format(raw.get("format", "png"))
    if not body.ramps:
        raise ApiError(422, "invalid_request", "give at least one ramp", "ramps")
    # The shared camera (null: the default view), checked as itself before views merge into it.
    raw["camera"] = camera = raw.get("camera") or {}
    ctx.params(raw, SHEET_KEYS)
    views = body.views if body.views is not None else [camera]
    if not views:
        raise ApiError(422, "invalid_request", "give at least one view", "views")
    cells = len(body.ramps) * len(views)
    if cells > ctx.settings.max_sheet_cells:
        raise LimitError(f"{cells} cells is over the limit of {ctx.settings.max_sheet_cells}",
                         "ramps")
    ramps = [await ctx.ramp(item, None, f"ramps[{i}]") for i, item in enumerate(body.ramps)]
    params_per_view = []
    for j, view in enumerate(views):
        if not isinstance(view, dict):
            raise ApiError(422, "invalid_request", "a view must be a camera object",
                           f"views[{j}]")
        try:
            params_per_view.append(ctx.params({**raw, "camera": {**camera, **view}}, SHEET_KEYS))
        except ShadeTableError as e:
            if e.field and e.field.startswith("camera"):
                e.field = f"views[{j}]" + e.field[len("camera"):]
            raise
    _, results, render_ms = await ctx.render(
        body.mesh, [(ramp, params) for ramp in ramps for params in params_per_view])
    images = [result.image for result, _ in results]
    grid = [images[i:i + len(views)] for i in range(0, len(images), len(views))]
    row_labels = [r.name or f"ramp {i + 1}" for i, r in enumerate(ramps)] if body.labels else None
    col_labels = [_camera_label(v) for v in views] if body.labels else None
    image = await run_in_threadpool(compose.contact_sheet, grid, row_labels, col_labels)
    data = await run_in_threadpool(compose.encode, image, fmt)
    return ctx.response(data, compose.IMAGE_FORMATS[fmt], render_ms)


@router.post("/turntable", summary="An animated orbit (WebP or GIF)", response_class=Response,
             responses={200: {"content": {"image/webp": {}, "image/gif": {}}}})
async def render_turntable(
    body: Annotated[TurntableRequest, Body(openapi_examples={
        "knot": {"summary": "24 frames", "value": TURNTABLE_EXAMPLE}})],
    ctx: Context,
) -> Response:
    raw = _raw(body, [256, 256])
    fmt = compose.image_format(raw.get("format", "webp"), compose.ANIMATION_FORMATS)
    frames = raw.get("frames", 24)
    if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
        raise ApiError(422, "invalid_request", "must be a whole number ≥ 1", "frames")
    if frames > ctx.settings.max_frames:
        raise LimitError(f"{frames} frames is over the limit of {ctx.settings.max_frames}",
                         "frames")
    fps = raw.get("fps", 12)
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not 1 <= fps <= 60:
        raise ApiError(422, "invalid_request", "must be a number in [1, 60]", "fps")
    ramp = await ctx.ramp(body.ramp, body.ramp_id)
    base = ctx.params(raw, TURNTABLE_KEYS)
    # One orbit from the requested yaw; frames past camera.yaw's range are still the same view.
    jobs = [(ramp, replace(base, camera=replace(base.camera,
                                                yaw=base.camera.yaw + 360.0 * i / frames)))
            for i in range(frames)]
    _, results, render_ms = await ctx.render(body.mesh, jobs)
    data = await run_in_threadpool(compose.animate, [r.image for r, _ in results], fmt,
                                   float(fps))
    return ctx.response(data, compose.ANIMATION_FORMATS[fmt], render_ms)
