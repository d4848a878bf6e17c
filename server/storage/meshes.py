"""Metadata of uploaded meshes. The bytes and the processed arrays live in the BlobStore:
``uploads/<sha256>`` (what was sent) and ``meshes/<id>.npz`` (``Mesh.save_npz``), so a restart
or a second process loads arrays without parsing the upload again.
"""

import time
from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import bindparam, delete, insert, select
from sqlalchemy.engine import Engine
from sqlalchemy.exc import IntegrityError

from server.storage.db import MeshRow, utcnow
from server.storage.errors import NotFound

ID_LENGTH = 32  # hex digits of the sha256 of the upload: 128 bits


def mesh_id_for(sha256: str) -> str:
    return sha256[:ID_LENGTH]


@dataclass(frozen=True)
class MeshRecord:
    id: str
    sha256: str
    name: str
    filename: str
    format: str
    size_bytes: int
    content_hash: str
    stats: dict
    created_at: datetime | None  # None until the store has added it


def _record(row) -> MeshRecord:
    return MeshRecord(
        row.id,
        row.sha256,
        row.name,
        row.filename,
        row.format,
        row.size_bytes,
        row.content_hash,
        row.stats,
        row.created_at,
    )


_COLS = (
    MeshRow.id,
    MeshRow.sha256,
    MeshRow.name,
    MeshRow.filename,
    MeshRow.format,
    MeshRow.size_bytes,
    MeshRow.content_hash,
    MeshRow.stats,
    MeshRow.created_at,
)


_CONTENT_HASH = select(MeshRow.content_hash).where(MeshRow.id == bindparam("id"))


class MeshStore:
    def __init__(self, engine: Engine):
        self.engine = engine

    def get(self, mesh_id: str) -> MeshRecord:
        with self.engine.connect() as conn:
            row = conn.execute(select(*_COLS).where(MeshRow.id == mesh_id)).first()
        if row is None:
            raise NotFound("mesh", mesh_id, "mesh")
        return _record(row)

    def content_hash(self, mesh_id: str) -> str:
        """The mesh's content hash alone: what a render of a mesh already in memory needs to
        know of its record (that it still exists, and its GPU cache key), a sixth of
        ``get``'s cost."""
        with self.engine.connect() as conn:
            value = conn.execute(_CONTENT_HASH, {"id": mesh_id}).scalar()
        if value is None:
            raise NotFound("mesh", mesh_id, "mesh")
        return value

    def find(self, mesh_id: str) -> MeshRecord | None:
        try:
            return self.get(mesh_id)
        except NotFound:
            return None

    def list(self) -> list[MeshRecord]:
        with self.engine.connect() as conn:
            rows = conn.execute(select(*_COLS).order_by(MeshRow.created_ns.desc())).all()
        return [_record(r) for r in rows]

    def add(self, record: MeshRecord) -> tuple[MeshRecord, bool]:
        """Insert; if the same bytes were stored meanwhile, return that row. -> (row, created)"""
        values = {
            "id": record.id,
            "sha256": record.sha256,
            "name": record.name[:255],
            "filename": record.filename[:255],
            "format": record.format,
            "size_bytes": record.size_bytes,
            "content_hash": record.content_hash,
            "stats": record.stats,
            "created_ns": time.time_ns(),
            "created_at": utcnow(),
            "note": "",
        }
        try:
            with self.engine.begin() as conn:
                conn.execute(insert(MeshRow), values)
        except IntegrityError:
            return self.get(record.id), False
        return self.get(record.id), True

    def delete(self, mesh_id: str) -> MeshRecord:
        record = self.get(mesh_id)
        with self.engine.begin() as conn:
            conn.execute(delete(MeshRow).where(MeshRow.id == mesh_id))
        return record
