from fastapi import APIRouter

from renderer.formats import FORMATS
from server import __version__
from server.deps import MeshServiceDep, RendererDep, SettingsDep

router = APIRouter(prefix="/api", tags=["health"])


@router.get("/health", summary="Liveness and what this server can do")
def health(settings: SettingsDep, renderer: RendererDep, meshes: MeshServiceDep) -> dict:
    info = renderer.info()
    engine = meshes.store.engine
    return {
        "status": "ok",
        "version": __version__,
        "renderer": info.get("renderer"),
        "gl": info,
        "database": engine.dialect.name,
        "formats": sorted(FORMATS),
        "builtins": meshes.builtin_names(),
        "limits": settings.limits(),
        "writes_need_api_key": bool(settings.api_key),
    }
