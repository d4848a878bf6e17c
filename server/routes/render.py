"""Renders: one image, a ramps × views contact sheet, an animated turntable.

The handlers resolve the mesh (in-process LRU, then the .npz cache), the ramp (inline, a saved
id or a preset name) and the parameters (``RenderParams.from_dict``, so errors match the CLI),
then await the GL worker. Only the 1D table changes when only the ramp does: the worker keeps
the mesh on the GPU under its content hash.
"""

import base64
import time
from typing import Annotated, Any

from fastapi import APIRouter, Body, Header
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, Response

from renderer import compose
from renderer.errors import LimitError, ShadeTableError
from renderer.ramp import Ramp, sample
from server.deps import MeshServiceDep, RampStoreDep, RendererDep, SettingsDep
from server.documents import parse_ramp, sampled
from server.errors import ApiError, not_found
from server.schemas import (
    RENDER_EXAMPLE,
    SHEET_EXAMPLE,
    TURNTABLE_EXAMPLE,
    TWO_TONE,
    RenderRequest,
    SheetRequest,
    TurntableRequest,
)
from server.storage import NotFound

router = APIRouter(prefix="/api/render", tags=["render"])

SERVER_KEYS = frozenset({"mesh", "ramp", "ramp_id", "format", "quality"})
SHEET_KEYS = SERVER_KEYS | {"ramps", "views", "labels"}
TURNTABLE_KEYS = SERVER_KEYS | {"frames", "fps"}
IMAGE_RESPONSES = {
    200: {"description": "the image (or JSON with Accept: application/json)",
          "content": {"image/png": {}, "image/webp": {}, "image/jpeg": {},
                      "application/json": {}}},
    404: {"description": "unknown mesh or ramp_id"},
    503: {"description": "render queue full or render timed out (Retry-After)"},
}


def _preset(name: str) -> Ramp | None:
    try:
        from renderer.presets import PRESETS
    except ImportError:
        return None
    return PRESETS.get(name)


def resolve_ramp(ramp: Any, ramp_id: str | None, store, field: str = "ramp") -> Ramp:
    if ramp is not None and ramp_id is not None:
        raise ApiError(422, "invalid_request", "give ramp or ramp_id, not both", "ramp_id")
    if ramp_id is None and isinstance(ramp, str):
        preset = _preset(ramp)
        if preset is not None:
            return preset
        ramp_id, field = ramp, field
    if ramp_id is not None:
        try:
            saved = store.get(ramp_id)
        except NotFound:
            raise not_found("saved ramp or preset", ramp_id,
                            "ramp_id" if field == "ramp" else field) from None
        return parse_ramp(saved.doc)
    if ramp is None:
        return _preset("lander-two-tone") or Ramp.from_dict(TWO_TONE)
    if hasattr(ramp, "raw"):
        ramp = ramp.raw()
    return parse_ramp(ramp, field)


def render_params(raw: dict, settings, ignore=SERVER_KEYS):
    from renderer.scene import RenderParams

    params = RenderParams.from_dict(raw, ignore=ignore)
    w, h = params.size
    if max(w, h) > settings.max_image:
        raise LimitError(f"{max(w, h)} pixels is over this server's limit of "
                         f"{settings.max_image}", "size")
    return params


def _raw(body) -> dict:
    return body.model_dump(exclude_unset=True)


def _wants_json(accept: str | None) -> bool:
    return bool(accept) and "application/json" in accept and "image/" not in accept


async def _render_one(renderer, meshes, mesh_id: str, ramp: Ramp, params):
    mesh = await run_in_threadpool(meshes.mesh, mesh_id)
    key = await run_in_threadpool(meshes.content_key, mesh_id, mesh)
    table = sample(ramp)
    result, timings = await renderer.render(mesh, key, table, params)
    return mesh, result, timings


def _ms(t0: float) -> float:
    return round((time.perf_counter() - t0) * 1000.0, 3)


@router.post("", summary="Render a mesh cel-shaded with a ramp", response_class=Response,
             responses=IMAGE_RESPONSES)
async def render(
    body: Annotated[RenderRequest, Body(openapi_examples={
        "torus": {"summary": "DESIGN §5 example", "value": RENDER_EXAMPLE},
        "minimal": {"summary": "only the mesh", "value": {"mesh": "sphere"}},
    })],
    settings: SettingsDep, renderer: RendererDep, meshes: MeshServiceDep, store: RampStoreDep,
    accept: Annotated[str | None, Header()] = None,
) -> Response:
    t0 = time.perf_counter()
    raw = _raw(body)
    fmt = compose.image_format(raw.get("format", "png"))
    ramp = await run_in_threadpool(resolve_ramp, body.ramp, body.ramp_id, store)
    params = render_params(raw, settings)
    mesh, result, timings = await _render_one(renderer, meshes, body.mesh, ramp, params)
    t1 = time.perf_counter()
    data = await run_in_threadpool(compose.encode, result.image, fmt)
    timings["encode_ms"] = _ms(t1)
    timings["request_ms"] = _ms(t0)
    headers = {"X-Render-Ms": f"{timings.get('total_ms', 0):.1f}", "Cache-Control": "no-store"}
    if _wants_json(accept):
        return JSONResponse({
            "image": base64.b64encode(data).decode("ascii"),
            "media_type": compose.IMAGE_FORMATS[fmt],
            "format": fmt,
            "size": [int(result.image.shape[1]), int(result.image.shape[0])],
            "ramp": sampled(ramp),
            "mesh": {"id": body.mesh, **mesh.stats()},
            "timings": timings,
        }, headers=headers)
    return Response(data, media_type=compose.IMAGE_FORMATS[fmt], headers=headers)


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
    settings: SettingsDep, renderer: RendererDep, meshes: MeshServiceDep, store: RampStoreDep,
) -> Response:
    t0 = time.perf_counter()
    raw = _raw(body)
    fmt = compose.image_format(raw.get("format", "png"))
    if not body.ramps:
        raise ApiError(422, "invalid_request", "give at least one ramp", "ramps")
    views = body.views if body.views is not None else [raw.get("camera") or {}]
    if not views:
        raise ApiError(422, "invalid_request", "give at least one view", "views")
    cells = len(body.ramps) * len(views)
    if cells > settings.max_sheet_cells:
        raise LimitError(f"{cells} cells is over the limit of {settings.max_sheet_cells}",
                         "ramps")
    if "size" not in raw:
        raw["size"] = [256, 256]
    ramps = []
    for i, item in enumerate(body.ramps):
        ramps.append(await run_in_threadpool(resolve_ramp, item, None, store, f"ramps[{i}]"))
    params_per_view = []
    for j, view in enumerate(views):
        if not isinstance(view, dict):
            raise ApiError(422, "invalid_request", "a view must be a camera object",
                           f"views[{j}]")
        merged = {**raw, "camera": {**(raw.get("camera") or {}), **view}}
        try:
            params_per_view.append(render_params(merged, settings, SHEET_KEYS))
        except ShadeTableError as e:
            if e.field and e.field.startswith("camera"):
                e.field = f"views[{j}]" + e.field[len("camera"):]
            raise
    grid, timings_total = [], 0.0
    for ramp in ramps:
        row = []
        for params in params_per_view:
            _, result, timings = await _render_one(renderer, meshes, body.mesh, ramp, params)
            timings_total += timings.get("total_ms", 0.0)
            row.append(result.image)
        grid.append(row)
    row_labels = [r.name or f"ramp {i + 1}" for i, r in enumerate(ramps)] if body.labels else None
    col_labels = [_camera_label(v) for v in views] if body.labels else None
    image = await run_in_threadpool(compose.contact_sheet, grid, row_labels, col_labels)
    data = await run_in_threadpool(compose.encode, image, fmt)
    return Response(data, media_type=compose.IMAGE_FORMATS[fmt],
                    headers={"X-Render-Ms": f"{timings_total:.1f}",
                             "X-Request-Ms": f"{_ms(t0):.1f}"})


@router.post("/turntable", summary="An animated orbit (WebP or GIF)", response_class=Response,
             responses={200: {"content": {"image/webp": {}, "image/gif": {}}}})
async def render_turntable(
    body: Annotated[TurntableRequest, Body(openapi_examples={
        "knot": {"summary": "24 frames", "value": TURNTABLE_EXAMPLE}})],
    settings: SettingsDep, renderer: RendererDep, meshes: MeshServiceDep, store: RampStoreDep,
) -> Response:
    t0 = time.perf_counter()
    raw = _raw(body)
    fmt = compose.image_format(raw.get("format", "webp"), compose.ANIMATION_FORMATS)
    frames = raw.get("frames", 24)
    if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
        raise ApiError(422, "invalid_request", "must be a whole number ≥ 1", "frames")
    if frames > settings.max_frames:
        raise LimitError(f"{frames} frames is over the limit of {settings.max_frames}", "frames")
    fps = raw.get("fps", 12)
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not 1 <= fps <= 60:
        raise ApiError(422, "invalid_request", "must be a number in [1, 60]", "fps")
    if "size" not in raw:
        raw["size"] = [256, 256]
    ramp = await run_in_threadpool(resolve_ramp, body.ramp, body.ramp_id, store)
    base = render_params(raw, settings, TURNTABLE_KEYS)
    camera = dict(raw.get("camera") or {})
    start = float(camera.get("yaw", base.camera.yaw))
    images, render_ms = [], 0.0
    for i in range(frames):
        camera["yaw"] = start + 360.0 * i / frames
        params = render_params({**raw, "camera": camera}, settings, TURNTABLE_KEYS)
        _, result, timings = await _render_one(renderer, meshes, body.mesh, ramp, params)
        render_ms += timings.get("total_ms", 0.0)
        images.append(result.image)
    data = await run_in_threadpool(compose.animate, images, fmt, float(fps))
    return Response(data, media_type=compose.ANIMATION_FORMATS[fmt],
                    headers={"X-Render-Ms": f"{render_ms:.1f}", "X-Request-Ms": f"{_ms(t0):.1f}"})
