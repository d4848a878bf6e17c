"""Service configuration: environment variables with the ``SHADE_TABLE_`` prefix.

Read through ``get_settings()`` (cached) or, inside a request, the ``SettingsDep`` alias; an app
made with ``create_app(settings)`` uses the object it was given, so tests never touch the
environment.
"""

import os
import socket
from functools import lru_cache
from pathlib import Path
from typing import Literal

import platformdirs
from pydantic import Field, field_validator, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from renderer.mesh import MeshLimits
from renderer.render.cost import RenderLimits
from renderer.render.params import MAX_SIZE

MiB = 1024 * 1024


def default_data_dir() -> Path:
    """The per-user data folder (``~/.local/share/shade-table`` on Linux)."""
    return Path(platformdirs.user_data_dir("shade-table", appauthor=False))


class Settings(BaseSettings):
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
        "folder",
        description=(
            "where uploads and parsed arrays are kept: 'folder' under data_dir, or 'database' "
            "(PostgreSQL only), shared by every server on that database; each server still "
            "caches parsed arrays under its own data_dir"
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
    max_upload_bytes: int = Field(64 * MiB, ge=1)
    max_body_bytes: int = Field(4 * MiB, ge=1024, description="JSON request bodies")
    max_triangles: int = Field(
        MeshLimits.max_triangles,
        ge=1,
        description=(
            "triangles of an uploaded mesh, glTF instances included: also what one render "
            "draws (~800 bytes each in the render process)"
        ),
    )
    max_vertices: int = Field(
        MeshLimits.max_vertices,
        ge=1,
        description=("vertices of an uploaded mesh, after splitting at creases and seams"),
    )
    max_accessor_bytes: int = Field(
        MeshLimits.max_accessor_bytes,
        ge=1,
        description=(
            "glTF: bytes all accessors declare (count × element size), those without data "
            "included, checked from the JSON before parsing"
        ),
    )
    max_texture_size: int = Field(
        MeshLimits.max_texture_size,
        ge=1,
        description=("texture side kept; larger textures are scaled down (with a warning)"),
    )
    max_texture_pixels: int = Field(
        MeshLimits.max_texture_pixels,
        ge=1,
        description=("pixels of one texture as decoded, read from its header first"),
    )
    max_texture_bytes: int = Field(
        MeshLimits.max_texture_bytes,
        ge=0,
        description=("all distinct textures of one mesh, RGBA after scaling down"),
    )
    upload_timeout_s: float = Field(
        MeshLimits.max_load_seconds,
        gt=0,
        description=(
            "processing one upload (unzip, parse, textures, normals), checked between steps"
        ),
    )
    max_image: int = Field(4096, ge=16, le=MAX_SIZE, description="largest render side, pixels")
    max_frame_samples: int = Field(
        RenderLimits.max_frame_samples,
        ge=1,
        description=(
            "G-buffer samples of one frame (width × height × MSAA × supersample²); 22 bytes each"
        ),
    )
    max_request_pixels: int = Field(
        RenderLimits.max_request_pixels,
        ge=1,
        description=("output pixels of a whole request (every sheet cell or turntable frame)"),
    )
    max_request_samples: int = Field(
        RenderLimits.max_request_samples,
        ge=1,
        description=("samples a whole request shades (frames × samples a frame): its time budget"),
    )
    max_sheet_cells: int = Field(64, ge=1)
    max_frames: int = Field(120, ge=1)
    max_queue: int = Field(16, ge=1, description="render jobs waiting before 503")
    render_timeout_s: float = Field(60.0, gt=0)
    gpu_cache_bytes: int = Field(512 * MiB, ge=0)
    mesh_cache_items: int = Field(32, ge=0, description="loaded meshes kept in memory")
    mesh_cache_bytes: int = Field(
        1024 * MiB,
        ge=0,
        description="bytes of loaded meshes kept in memory (the newest is kept whatever its size)",
    )
    retry_after_s: int = Field(2, ge=1)
    renderer: bool = Field(True, description="start the GL render worker")
    cors_origins: list[str] = Field(default_factory=list)

    @field_validator("data_dir")
    @classmethod
    def _expand(cls, value: Path) -> Path:
        return Path(value).expanduser()

    @model_validator(mode="after")
    def _blob_store_needs_postgresql(self) -> "Settings":
        if self.blob_store != "database":
            return self
        from server.storage.db import is_postgresql

        if not is_postgresql(self.resolved_database_url):
            raise ValueError(
                "SHADE_TABLE_BLOB_STORE=database keeps blobs in PostgreSQL: set "
                "SHADE_TABLE_DATABASE_URL to a postgresql+psycopg://... URL, or use "
                "SHADE_TABLE_BLOB_STORE=folder"
            )
        return self

    @property
    def node(self) -> str:
        return self.node_name or f"{socket.gethostname()}-{os.getpid()}"

    def limits(self) -> dict[str, int | float]:
        """Every limit this server applies (the ``max_*`` and ``*_timeout_s`` settings), for
        /api/health: clients can size their requests before they send them."""
        return {
            name: getattr(self, name)
            for name in type(self).model_fields
            if name.startswith("max_") or name.endswith("_timeout_s")
        }

    def mesh_limits(self) -> MeshLimits:
        return MeshLimits(
            max_bytes=self.max_upload_bytes,
            max_triangles=self.max_triangles,
            max_vertices=self.max_vertices,
            max_texture_size=self.max_texture_size,
            max_accessor_bytes=self.max_accessor_bytes,
            max_texture_pixels=self.max_texture_pixels,
            max_texture_bytes=self.max_texture_bytes,
            max_load_seconds=self.upload_timeout_s,
        )

    def render_limits(self) -> RenderLimits:
        return RenderLimits(
            self.max_image,
            self.max_frame_samples,
            self.max_request_pixels,
            self.max_request_samples,
        )

    @property
    def resolved_database_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{self.data_dir / 'shade-table.db'}"


@lru_cache
def get_settings() -> Settings:
    return Settings()
