"""Health: what this server is and can do, and whether a load balancer should send it work.

Behind a balancer each server names itself (``SHADE_TABLE_NODE_NAME``, default
``<hostname>-<pid>``) and says whether it is ready: its GL render process is up, its database
answers, and it is not draining after a SIGTERM. ``/api/health`` always answers 200 (it is the
liveness check, and lists the limits); ``/api/health/ready`` answers 503 with Retry-After while
the node is not ready, for balancers that only look at the status.
"""

import os

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from renderer.errors import BusyError
from renderer.formats import FORMATS
from server import __version__
from server.deps import MeshServiceDep, RendererDep, SettingsDep
from server.rendering import Draining, RenderService
from server.storage.db import ping

router = APIRouter(prefix="/api", tags=["health"])


class NotReady(BusyError):
    """The node can't take renders now: no GL, or no database."""

    code = "not_ready"


def readiness(renderer: RenderService, engine) -> dict[str, bool]:
    """Each condition of readiness; the node is ready when all hold."""
    worker = renderer.worker
    return {
        "gl": worker is not None and worker.pid is not None,
        "database": ping(engine),
        "accepting_renders": not renderer.draining,
    }


def node(settings, renderer: RenderService, checks: dict[str, bool]) -> dict:
    return {
        "node": settings.node,
        "pid": os.getpid(),
        "ready": all(checks.values()),
        "checks": checks,
        "draining": renderer.draining,
        "renders_in_flight": renderer.in_flight,
    }


@router.get("/health", summary="Liveness and what this server can do")
async def health(settings: SettingsDep, renderer: RendererDep, meshes: MeshServiceDep) -> dict:
    engine = meshes.store.engine
    checks = await run_in_threadpool(readiness, renderer, engine)
    info = renderer.info()
    return {
        "status": "ok",
        **node(settings, renderer, checks),
        "version": __version__,
        "renderer": info.get("renderer"),
        "gl": info,
        "database": engine.dialect.name,
        "blob_store": settings.blob_store,
        "formats": sorted(FORMATS),
        "builtins": meshes.builtin_names(),
        "limits": settings.limits(),
        "writes_need_api_key": bool(settings.api_key),
    }


@router.get("/health/ready", include_in_schema=False)
async def ready(settings: SettingsDep, renderer: RendererDep, meshes: MeshServiceDep) -> dict:
    """200 when this node should get renders; 503 + Retry-After (``draining`` or
    ``not_ready``, naming what is down) when not."""
    checks = await run_in_threadpool(readiness, renderer, meshes.store.engine)
    if renderer.draining:
        raise Draining(f"server {settings.node} is shutting down")
    down = [name for name, ok in checks.items() if not ok]
    if down:
        what = {
            "gl": "its GL render process is not running",
            "database": "its database does not answer",
        }
        raise NotReady(
            f"server {settings.node} is not ready: " + "; ".join(what[name] for name in down)
        )
    return node(settings, renderer, checks)
