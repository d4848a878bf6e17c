"""The app factory. Nothing long-lived is created at import time: the database, the blob store
and the GL render worker open in ``lifespan`` and close with it."""

import logging
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from sqlalchemy.engine import Engine

from server import __version__, errors, openapi
from server.drain import RenderAdmission, drain_on_sigterm
from server.limits import BodyLimitMiddleware
from server.meshes import ARRAYS, MeshService
from server.rendering import RenderService
from server.routes import docs, health, library, meshes, ramps, render, web
from server.settings import Settings, get_settings
from server.storage import (
    BlobStore,
    DatabaseBlobStore,
    FolderBlobStore,
    MeshStore,
    RampStore,
    make_engine,
)

log = logging.getLogger("shade_table.server")

UPLOAD_PATHS = frozenset({"/api/meshes", "/api/ramps/import"})

DESCRIPTION = """\
Design toon ramps (shade tables), export them in the formats engines read, and preview them on
your meshes, cel-shaded on the server.

Errors are JSON: `{"error": {"code", "message", "field"}}`. Saved ramps need the `edit_token`
from their creation in `X-Edit-Token` to change or delete.
"""


def open_blobs(settings: Settings, engine: Engine) -> BlobStore:
    """The configured blob store. With ``database`` the data folder still holds this server's
    parsed arrays (a cache) and its upload temp files."""
    local = FolderBlobStore(settings.data_dir / "blobs")
    if settings.blob_store == "database":
        return DatabaseBlobStore(engine, local, cached_kinds={ARRAYS})
    if engine.dialect.name != "sqlite":
        log.warning(
            "the database is shared but uploads stay in this server's folder: set "
            "SHADE_TABLE_BLOB_STORE=database so every server sees them"
        )
    return local


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        engine = make_engine(
            settings.resolved_database_url, application_name=f"shade-table {settings.node}"
        )
        blobs = open_blobs(settings, engine)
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
        restore_sigterm = drain_on_sigterm(renderer, settings.shutdown_grace_s)
        try:
            yield
        finally:
            restore_sigterm()
            renderer.close()
            app.state.meshes.drafts.close()
            engine.dispose()

    app = FastAPI(
        title="shade-table",
        version=__version__,
        description=DESCRIPTION,
        lifespan=lifespan,
        # /docs and /redoc come from routes/docs.py, their assets served here, not from a CDN.
        docs_url=None,
        redoc_url=None,
        separate_input_output_schemas=False,  # one schema per model: see server/openapi.py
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
    openapi.install(app)
    # Innermost of the middleware, so a "draining" refusal still gets the CORS headers.
    app.add_middleware(RenderAdmission)
    app.add_middleware(
        BodyLimitMiddleware,
        default_limit=settings.max_body_bytes,
        upload_limit=settings.max_upload_bytes,
        upload_paths=UPLOAD_PATHS,
    )
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["*"],
            allow_headers=["*"],
            expose_headers=["Content-Disposition", "X-Render-Ms", "ETag"],
        )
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
