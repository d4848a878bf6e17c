"""Service configuration: environment variables with the ``SHADE_TABLE_`` prefix.

Read through ``get_settings()`` (cached) or, inside a request, the ``SettingsDep`` alias; an app
made with ``create_app(settings)`` uses the object it was given, so tests never touch the
environment.

The limits are not written out here: each is declared once, as a ``renderer.limits.limit()``
field of its subsystem's dataclass, and ``LIMITS`` below gathers them; their ``Settings`` fields
are made from it (docs/ARCHITECTURE.md, "How to add a limit").
"""

import os
import socket
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal, TypeVar, cast

import platformdirs
from pydantic import Field, create_model, field_validator, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from renderer.formats.cost import ExportLimits
from renderer.limits import Limit, declared, limit
from renderer.mesh import MeshLimits
from renderer.render.cost import RenderLimits

MiB = 1024 * 1024
LimitsT = TypeVar("LimitsT")


def default_data_dir() -> Path:
    """The per-user data folder (``~/.local/share/shade-table`` on Linux)."""
    return Path(platformdirs.user_data_dir("shade-table", appauthor=False))


@dataclass(frozen=True)
class ServiceLimits:
    """The limits the HTTP service applies itself (the renderer's are its own dataclasses)."""

    max_body_bytes: int = limit(
        4 * MiB, "a JSON body", unit="bytes", ge=1024, reader="HTTP body (server.limits)"
    )
    max_sheet_cells: int = limit(64, "a sheet's cells (ramps × views)", unit="cells")
    max_frames: int = limit(120, "a turntable's frames", unit="frames")
    max_queue: int = limit(
        16,
        "render jobs waiting; past it, 503 with Retry-After",
        unit="jobs",
        reader="render queue (server.rendering)",
    )
    render_timeout_s: float = limit(
        60.0,
        "a whole render request, sheets and turntables included; past it the render process "
        "is stopped and restarted, and the request gets 503",
        unit="s",
        reader="render queue (server.rendering)",
    )


#: Every limit, in the order the docs list them: the one registry ``Settings``, ``/api/health``
#: and the docs' tables (``tools/limits_table.py``) are made from. A new limits dataclass is
#: one more line here; a new limit in an existing one, nothing.
LIMITS: tuple[Limit, ...] = (
    declared(MeshLimits, "upload (renderer.mesh)")
    + declared(RenderLimits, "render cost (renderer.render.cost)")
    + declared(ServiceLimits, "API (server.routes)")
    + declared(ExportLimits, "export cost (renderer.formats.cost)")
)


def _limit_field(spec: Limit) -> tuple[type, Any]:
    return spec.type, Field(
        spec.default, description=spec.description, ge=spec.ge, gt=spec.gt, le=spec.le
    )


# The limit settings as pydantic fields, made from LIMITS; ``Settings`` adds the rest. Cast to
# Any: their names come from the registry, so no type checker can see them (pydantic's mypy
# plugin would type the made model as having none, and refuse ``settings.max_queue``); code
# that wants them typed asks for its dataclass, ``settings.limits_for(MeshLimits)``.
_LimitSettings: Any = cast(
    Any,
    create_model(
        "_LimitSettings",
        __base__=BaseSettings,
        **{spec.setting: _limit_field(spec) for spec in LIMITS},  # type: ignore[call-overload]
    ),
)


class Settings(_LimitSettings):
    """The settings; every limit of ``LIMITS`` is a field too (``settings.max_triangles``)."""

    model_config = SettingsConfigDict(env_prefix="SHADE_TABLE_", extra="ignore")

    data_dir: Path = Field(
        default_factory=default_data_dir,
        description="meshes, blobs and the default SQLite database",
    )
    database_url: str | None = Field(
        None,
        description="SQLAlchemy URL; default sqlite:///<data_dir>/shade-table.db. "
        "PostgreSQL: postgresql+psycopg://user:pass@host/db",
    )
    blob_store: Literal["folder", "database"] = Field(
        "folder",  # replaced by _default_blob_store when not set
        description=(
            "where uploads and parsed arrays are kept: 'folder' under data_dir, or 'database' "
            "(PostgreSQL only), shared by every server on that database; each server still "
            "caches parsed arrays under its own data_dir. Default: 'database' when "
            "database_url is PostgreSQL (servers sharing a database then share the uploads "
            "too), 'folder' otherwise"
        ),
    )
    node_name: str | None = Field(
        None,
        max_length=200,
        description=(
            "this server's name in /api/health and PostgreSQL's pg_stat_activity; default "
            "<hostname>-<pid>"
        ),
    )
    shutdown_grace_s: float = Field(
        65.0,
        gt=0,
        description=(
            "after SIGTERM, how long renders in flight may still run before the server stops "
            "anyway (new renders get 503 meanwhile)"
        ),
    )
    api_key: str | None = Field(None, description="when set, writes need X-API-Key")
    gpu_cache_bytes: int = Field(512 * MiB, ge=0)
    mesh_cache_items: int = Field(32, ge=0, description="loaded meshes kept in memory")
    mesh_cache_bytes: int = Field(
        1024 * MiB,
        ge=0,
        description="bytes of loaded meshes kept in memory (the newest is kept whatever its size)",
    )
    export_workers: int = Field(2, ge=1, le=64, description="processes writing exports at once")
    retry_after_s: int = Field(2, ge=1)
    renderer: bool = Field(True, description="start the GL render worker")
    cors_origins: list[str] = Field(default_factory=list)

    @field_validator("data_dir")
    @classmethod
    def _expand(cls, value: Path) -> Path:
        return Path(value).expanduser()

    @model_validator(mode="before")
    @classmethod
    def _default_blob_store(cls, data: Any) -> Any:
        """No blob store set: 'database' when the database is PostgreSQL, which other servers
        may share (with a folder each they could not see each other's uploads: the default
        that failed in issue 19), else 'folder'. A setting given explicitly wins."""
        if isinstance(data, dict) and data.get("blob_store") is None:
            from server.storage.db import is_postgresql

            url = data.get("database_url")
            shared = bool(url) and is_postgresql(str(url))
            data = {**data, "blob_store": "database" if shared else "folder"}
        return data

    @model_validator(mode="after")
    def _blob_store_needs_postgresql(self) -> "Settings":
        if self.blob_store == "database" and not self.shared_database:
            raise ValueError(
                "SHADE_TABLE_BLOB_STORE=database keeps blobs in PostgreSQL: set "
                "SHADE_TABLE_DATABASE_URL to a postgresql+psycopg://... URL, or use "
                "SHADE_TABLE_BLOB_STORE=folder"
            )
        return self

    @property
    def shared_database(self) -> bool:
        """Whether the database is PostgreSQL, which other servers may share."""
        from server.storage.db import is_postgresql

        return is_postgresql(self.resolved_database_url)

    @property
    def node(self) -> str:
        return self.node_name or f"{socket.gethostname()}-{os.getpid()}"

    def limits(self) -> dict[str, int | float]:
        """Every limit this server applies (``LIMITS``), for /api/health: clients can size
        their requests before they send them."""
        return {spec.setting: getattr(self, spec.setting) for spec in LIMITS}

    def limits_for(self, owner: type[LimitsT]) -> LimitsT:
        """One limits dataclass with this server's values."""
        return owner(**{s.attribute: getattr(self, s.setting) for s in LIMITS if s.owner is owner})

    def mesh_limits(self) -> MeshLimits:
        return self.limits_for(MeshLimits)

    def render_limits(self) -> RenderLimits:
        return self.limits_for(RenderLimits)

    def export_limits(self) -> ExportLimits:
        return self.limits_for(ExportLimits)

    @property
    def resolved_database_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{self.data_dir / 'shade-table.db'}"


@lru_cache
def get_settings() -> Settings:
    return Settings()
