"""The app factory. Nothing long-lived is created at import time: the database, the blob folder
and the GL render worker open in ``lifespan`` and close with it."""

import logging
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware

from server import __version__, errors
from server.limits import BodyLimitMiddleware
from server.meshes import MeshService
from server.rendering import RenderService
from server.routes import docs, health, library, meshes, ramps, render, web
from server.settings import Settings, get_settings
from server.storage import BlobStore, MeshStore, RampStore, make_engine

log = logging.getLogger("shade_table.server")

UPLOAD_PATHS = frozenset({"/api/meshes", "/api/ramps/import"})

DESCRIPTION = """\
Design toon ramps (shade tables), export them in the formats engines read, and preview them on
your meshes, cel-shaded on the server.

Errors are JSON: `{"error": {"code", "message", "field"}}`. Saved ramps need the `edit_token`
from their creation in `X-Edit-Token` to change or delete.
"""


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        engine = make_engine(settings.resolved_database_url)
        blobs = BlobStore(settings.data_dir / "blobs")
        # Uploads a killed process left half-written; live servers' in-flight files are kept.
        if stale := blobs.clean_temp():
            log.info("removed %d temp file(s) left by stopped processes", len(stale))
        renderer = RenderService(settings)
        renderer.start()
        app.state.engine = engine
        app.state.blobs = blobs
        app.state.ramps = RampStore(engine)
        app.state.meshes = MeshService(settings, MeshStore(engine), blobs)
        app.state.renderer = renderer
        try:
            yield
        finally:
            renderer.close()
            engine.dispose()

    app = FastAPI(
        title="shade-table",
        version=__version__,
        description=DESCRIPTION,
        lifespan=lifespan,
        # /docs and /redoc come from routes/docs.py, their assets served here, not from a CDN.
        docs_url=None,
        redoc_url=None,
        openapi_tags=[
            {"name": "ramps", "description": "sample, export and import ramps; presets"},
            {"name": "library", "description": "saved ramps"},
            {"name": "meshes", "description": "built-in and uploaded meshes"},
            {"name": "render", "description": "cel-shaded previews"},
            {"name": "health"},
        ],
    )
    app.state.settings = settings
    errors.install(app)
    app.add_middleware(BodyLimitMiddleware, default_limit=settings.max_body_bytes,
                       upload_limit=settings.max_upload_bytes, upload_paths=UPLOAD_PATHS)
    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=settings.cors_origins,
                           allow_methods=["*"], allow_headers=["*"],
                           expose_headers=["Content-Disposition", "X-Render-Ms", "ETag"])
    app.include_router(health.router)
    # Fixed /api/ramps/... paths before the library's /api/ramps/{id} ones.
    app.include_router(ramps.router)
    app.include_router(ramps.presets_router)
    app.include_router(ramps.formats_router)
    app.include_router(library.router)
    app.include_router(meshes.router)
    app.include_router(render.router)
    app.include_router(docs.router)
    app.include_router(web.router)
    app.mount("/static", web.static_files(), name="static")
    # The editor's modules import each other by relative path from "/": serve them there too,
    # after every API route so it never shadows one.
    app.mount("/", web.static_files(), name="web")
    return app
