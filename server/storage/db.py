"""Engine and schema. One database holds saved ramps and mesh metadata.

SQLite (the default) runs in WAL mode with a busy timeout, so readers never block the writer and
concurrent writers queue instead of failing with "database is locked". Every write the stores
issue is a single statement, so no transaction ever has to upgrade a read lock to a write lock
(the case a busy timeout cannot resolve). PostgreSQL gets the same statements through psycopg 3.

Durability: a write is acknowledged only after its transaction commits, and a committed write
survives a crash of the process and of the machine. SQLite runs with ``synchronous=FULL``: in
WAL mode every commit fsyncs the WAL before returning (``NORMAL`` would survive a killed
process but could lose the last commits to a power cut). PostgreSQL's default
``synchronous_commit=on`` gives the same guarantee; the service does not change it.
"""

from datetime import UTC, datetime
from pathlib import Path

from sqlalchemy import JSON, BigInteger, DateTime, Integer, String, Text, create_engine, event
from sqlalchemy.engine import Engine, make_url
from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

SQLITE_BUSY_TIMEOUT_MS = 30_000


class Base(DeclarativeBase):
    pass


def utcnow() -> datetime:
    return datetime.now(UTC)


class RampRow(Base):
    """A saved ramp. ``doc`` is the ramp document as Ramp.to_dict() wrote it."""

    __tablename__ = "ramps"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    name: Mapped[str] = mapped_column(String(200), index=True)
    doc: Mapped[dict] = mapped_column(JSON)
    edit_token_hash: Mapped[str] = mapped_column(String(64))
    version: Mapped[int] = mapped_column(Integer, default=1)
    # Nanoseconds since the epoch: orders "newest first" without relying on timestamp
    # resolution, which differs between SQLite and PostgreSQL.
    created_ns: Mapped[int] = mapped_column(BigInteger, index=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class MeshRow(Base):
    """An uploaded mesh. ``id`` is derived from the sha256 of the uploaded bytes."""

    __tablename__ = "meshes"

    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    sha256: Mapped[str] = mapped_column(String(64), unique=True)
    name: Mapped[str] = mapped_column(String(255))
    filename: Mapped[str] = mapped_column(String(255))
    format: Mapped[str] = mapped_column(String(32))
    size_bytes: Mapped[int] = mapped_column(BigInteger)
    content_hash: Mapped[str] = mapped_column(String(128))
    stats: Mapped[dict] = mapped_column(JSON)
    created_ns: Mapped[int] = mapped_column(BigInteger, index=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    note: Mapped[str] = mapped_column(Text, default="")


def make_engine(url: str) -> Engine:
    """An engine for ``url``, with SQLite tuned for concurrent use; creates the tables."""
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite":
        if parsed.database and parsed.database != ":memory:":
            Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(
            url,
            connect_args={"check_same_thread": False, "timeout": SQLITE_BUSY_TIMEOUT_MS / 1000},
            pool_size=10,
            max_overflow=20,
        )

        @event.listens_for(engine, "connect")
        def _pragmas(dbapi_conn, _record):
            cur = dbapi_conn.cursor()
            cur.execute("PRAGMA journal_mode=WAL")
            cur.execute("PRAGMA synchronous=FULL")
            cur.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
            cur.close()
    else:
        engine = create_engine(url, pool_size=10, max_overflow=20, pool_pre_ping=True)
    try:
        Base.metadata.create_all(engine)
    except DBAPIError:
        # Several server processes starting at once on PostgreSQL race on CREATE TABLE; the
        # loser finds the tables on its second look.
        Base.metadata.create_all(engine)
    return engine
