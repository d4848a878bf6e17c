"""Engine and schema. One database holds saved ramps and mesh metadata (and, with
``SHADE_TABLE_BLOB_STORE=database`` on PostgreSQL, the blobs: ``blobs`` and ``blob_chunks``).

SQLite (the default) runs in WAL mode with a busy timeout, so readers never block the writer and
concurrent writers queue instead of failing with "database is locked". Every write the stores
issue is a single statement, so no transaction ever has to upgrade a read lock to a write lock
(the case a busy timeout cannot resolve). PostgreSQL gets the same statements through psycopg 3;
only the database blob store (PostgreSQL only) writes several statements in one transaction.

Durability: a write is acknowledged only after its transaction commits, and a committed write
survives a crash of the process and of the machine. SQLite runs with ``synchronous=FULL``: in
WAL mode every commit fsyncs the WAL before returning (``NORMAL`` would survive a killed
process but could lose the last commits to a power cut). PostgreSQL's default
``synchronous_commit=on`` gives the same guarantee; the service does not change it.
"""

from datetime import UTC, datetime
from pathlib import Path

from sqlalchemy import (
    JSON,
    BigInteger,
    DateTime,
    ForeignKeyConstraint,
    Integer,
    LargeBinary,
    String,
    Text,
    create_engine,
    event,
    text,
)
from sqlalchemy.engine import Engine, make_url
from sqlalchemy.exc import DBAPIError, SQLAlchemyError
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

SQLITE_BUSY_TIMEOUT_MS = 30_000
# A PostgreSQL that doesn't answer must not hold a request (or the readiness check) for the
# operating system's TCP timeout of minutes.
PG_CONNECT_TIMEOUT_S = 5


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


class BlobRow(Base):
    """A blob of the database blob store. Inserted first in the transaction that writes its
    chunks (the claim that makes a second writer of the same key wait, then skip), and
    visible to others only with all of them."""

    __tablename__ = "blobs"

    kind: Mapped[str] = mapped_column(String(16), primary_key=True)
    key: Mapped[str] = mapped_column(String(160), primary_key=True)
    size: Mapped[int] = mapped_column(BigInteger)
    chunks: Mapped[int] = mapped_column(Integer)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class BlobChunkRow(Base):
    """Bytes ``seq * CHUNK`` onwards of a blob; deleting the blob deletes its chunks."""

    __tablename__ = "blob_chunks"
    __table_args__ = (
        ForeignKeyConstraint(["kind", "key"], ["blobs.kind", "blobs.key"], ondelete="CASCADE"),
    )

    kind: Mapped[str] = mapped_column(String(16), primary_key=True)
    key: Mapped[str] = mapped_column(String(160), primary_key=True)
    seq: Mapped[int] = mapped_column(Integer, primary_key=True)
    data: Mapped[bytes] = mapped_column(LargeBinary)


def is_postgresql(url: str) -> bool:
    return make_url(url).get_backend_name() == "postgresql"


def ping(engine: Engine) -> bool:
    """Whether the database answers a trivial query now (the readiness check)."""
    try:
        with engine.connect() as conn:
            conn.execute(text("SELECT 1"))
    except SQLAlchemyError:
        return False
    return True


def make_engine(url: str, application_name: str | None = None) -> Engine:
    """An engine for ``url``, with SQLite tuned for concurrent use; creates the tables.
    ``application_name`` labels this server's PostgreSQL sessions (``pg_stat_activity``)."""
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
        connect_args: dict = {}
        if parsed.get_backend_name() == "postgresql":
            connect_args["connect_timeout"] = PG_CONNECT_TIMEOUT_S
            if application_name:  # PostgreSQL keeps 63 bytes of it
                connect_args["application_name"] = application_name[:63]
        engine = create_engine(
            url, pool_size=10, max_overflow=20, pool_pre_ping=True, connect_args=connect_args
        )
    try:
        Base.metadata.create_all(engine)
    except DBAPIError:
        # Several server processes starting at once on PostgreSQL race on CREATE TABLE; the
        # loser finds the tables on its second look.
        Base.metadata.create_all(engine)
    return engine
