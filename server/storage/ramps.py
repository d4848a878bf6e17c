"""The saved-ramp library.

Ids and edit tokens come from ``secrets``; only a hash of the token is stored, and the token is
returned once, on create. Every write is one statement whose WHERE clause carries the id, the
token hash and (optionally) the expected version, so a PUT replaces the document atomically and
two concurrent PUTs both land, in some order, each bumping ``version`` once.
"""

import hashlib
import secrets
import time
from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import delete, func, insert, select, update
from sqlalchemy.engine import Engine

from server.storage.db import RampRow, utcnow
from server.storage.errors import Conflict, Forbidden, NotFound

ID_BYTES = 16  # 128 bits: ids can't be guessed or enumerated
TOKEN_BYTES = 24
KIND = "saved ramp"


@dataclass(frozen=True)
class SavedRamp:
    id: str
    name: str
    doc: dict
    version: int
    created_at: datetime
    updated_at: datetime


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8", "surrogatepass")).hexdigest()


def _saved(row) -> SavedRamp:
    return SavedRamp(row.id, row.name, row.doc, row.version, row.created_at, row.updated_at)


def _escape_like(text: str) -> str:
    return text.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_")


class RampStore:
    def __init__(self, engine: Engine):
        self.engine = engine

    def create(self, doc: dict) -> tuple[SavedRamp, str]:
        """Store ``doc`` (a validated ramp document) -> (saved ramp, edit token)."""
        return self.create_many([doc])[0]

    def create_many(self, docs: list[dict]) -> list[tuple[SavedRamp, str]]:
        """Several ramps in one transaction (imports, and the 10 000-id test)."""
        now = utcnow()
        base_ns = time.time_ns()
        rows, out = [], []
        for i, doc in enumerate(docs):
            token = secrets.token_urlsafe(TOKEN_BYTES)
            row = {
                "id": secrets.token_urlsafe(ID_BYTES),
                "name": doc.get("name", "")[:200],
                "doc": doc,
                "edit_token_hash": hash_token(token),
                "version": 1,
                "created_ns": base_ns + i,
                "created_at": now,
                "updated_at": now,
            }
            rows.append(row)
            out.append((SavedRamp(row["id"], row["name"], doc, 1, now, now), token))
        with self.engine.begin() as conn:
            conn.execute(insert(RampRow), rows)
        return out

    def get(self, ramp_id: str) -> SavedRamp:
        with self.engine.connect() as conn:
            row = conn.execute(select(RampRow).where(RampRow.id == ramp_id)).first()
        if row is None:
            raise NotFound(KIND, ramp_id)
        return _saved(row)

    def list(
        self, q: str | None = None, limit: int = 50, offset: int = 0
    ) -> tuple[list[SavedRamp], int]:
        """Newest first; ``q`` matches a case-insensitive substring of the name."""
        where = []
        if q:
            where.append(RampRow.name.ilike(f"%{_escape_like(q)}%", escape="\\"))
        cols = (
            RampRow.id,
            RampRow.name,
            RampRow.doc,
            RampRow.version,
            RampRow.created_at,
            RampRow.updated_at,
        )
        with self.engine.connect() as conn:
            rows = conn.execute(
                select(*cols)
                .where(*where)
                .order_by(RampRow.created_ns.desc(), RampRow.id.desc())
                .limit(limit)
                .offset(offset)
            ).all()
            total = conn.execute(select(func.count()).select_from(RampRow).where(*where)).scalar()
        return [_saved(r) for r in rows], int(total or 0)

    def update(
        self, ramp_id: str, token: str | None, doc: dict, expected_version: int | None = None
    ) -> SavedRamp:
        """Replace the document in one statement; raise NotFound/Forbidden/Conflict."""
        now = utcnow()
        where = [RampRow.id == ramp_id, RampRow.edit_token_hash == hash_token(token or "")]
        if expected_version is not None:
            where.append(RampRow.version == expected_version)
        with self.engine.begin() as conn:
            result = conn.execute(
                update(RampRow)
                .where(*where)
                .values(
                    doc=doc,
                    name=doc.get("name", "")[:200],
                    version=RampRow.version + 1,
                    updated_at=now,
                )
                .returning(
                    RampRow.id,
                    RampRow.name,
                    RampRow.doc,
                    RampRow.version,
                    RampRow.created_at,
                    RampRow.updated_at,
                )
            )
            row = result.first()
        if row is None:
            self._why_not(ramp_id, token, expected_version)
        return _saved(row)

    def delete(self, ramp_id: str, token: str | None) -> None:
        with self.engine.begin() as conn:
            result = conn.execute(
                delete(RampRow).where(
                    RampRow.id == ramp_id, RampRow.edit_token_hash == hash_token(token or "")
                )
            )
        if result.rowcount == 0:
            self._why_not(ramp_id, token, None)

    def _why_not(self, ramp_id: str, token: str | None, expected_version: int | None):
        with self.engine.connect() as conn:
            row = conn.execute(
                select(RampRow.edit_token_hash, RampRow.version).where(RampRow.id == ramp_id)
            ).first()
        if row is None:
            raise NotFound(KIND, ramp_id)
        if not token or not secrets.compare_digest(row.edit_token_hash, hash_token(token)):
            raise Forbidden(KIND, ramp_id)
        raise Conflict(KIND, ramp_id, row.version, expected_version)
