"""Blobs in PostgreSQL: the store several servers share (``SHADE_TABLE_BLOB_STORE=database``).

A blob is one ``blobs`` row (its size and chunk count) and ``blob_chunks`` rows of at most
``CHUNK`` bytes, all written in one transaction: a server killed mid-write leaves nothing that
another server can see, and PostgreSQL's ``synchronous_commit=on`` makes a returned write
durable. Bytes stream in from a local file and out to one a chunk at a time (one statement a
chunk, both ways), so no blob is ever whole in memory, whatever its size.

The ``blobs`` row is inserted first (``ON CONFLICT DO NOTHING``): two servers storing the same
key at once store it once, the second waiting on the first's transaction and then finding the
blob there. Keys are content addresses, so the blob it finds holds the same bytes.

Kinds named in ``cached_kinds`` (the parsed arrays) are also kept in this server's own folder
and read from there, fetched from the database on a miss. A blob of another kind that the
database lacks but the folder holds (an upload from before the server used the database) is
moved from the folder into the database when it is read, so the other servers have it too.
Whether a cached copy may still be used is not this store's question: the services check the
shared metadata first.
"""

import contextlib
import math
import os
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

from sqlalchemy import delete, insert, select
from sqlalchemy.dialects.postgresql import insert as pg_insert
from sqlalchemy.engine import Engine

from server.storage.blobs import BlobNotFound, FolderBlobStore, check_key
from server.storage.db import BlobChunkRow, BlobRow, utcnow

CHUNK = 1024 * 1024


class DatabaseBlobStore:
    def __init__(self, engine: Engine, local: FolderBlobStore, cached_kinds: Iterable[str] = ()):
        if engine.dialect.name != "postgresql":
            raise ValueError(f"the database blob store needs PostgreSQL, not {engine.dialect.name}")
        self.engine = engine
        self.local = local
        self.cached_kinds = frozenset(cached_kinds)

    @staticmethod
    def _name(key: str, suffix: str) -> str:
        return f"{check_key(key)}{suffix}"

    def exists(self, kind: str, key: str, suffix: str = "") -> bool:
        name = self._name(key, suffix)
        with self.engine.connect() as conn:
            return (
                conn.execute(
                    select(BlobRow.size).where(BlobRow.kind == kind, BlobRow.key == name)
                ).first()
                is not None
            )

    def temp_file(self, suffix: str = ""):
        return self.local.temp_file(suffix)

    def clean_temp(self) -> list[Path]:
        return self.local.clean_temp()

    def adopt(self, tmp_path: Path, kind: str, key: str, suffix: str = "") -> None:
        tmp_path = Path(tmp_path)
        try:
            self._put(kind, self._name(key, suffix), tmp_path)
        except BaseException:
            tmp_path.unlink(missing_ok=True)
            raise
        if kind in self.cached_kinds:
            self.local.adopt(tmp_path, kind, key, suffix)
        else:
            tmp_path.unlink(missing_ok=True)

    def write_with(self, kind: str, key: str, suffix: str, writer: Callable[[Path], None]) -> None:
        name = self._name(key, suffix)
        if kind in self.cached_kinds:
            self._put(kind, name, self.local.write_with(kind, key, suffix, writer))
            return
        with self._scratch(suffix) as tmp:
            writer(tmp)
            self._put(kind, name, tmp)

    @contextlib.contextmanager
    def local_file(self, kind: str, key: str, suffix: str = "") -> Iterator[Path]:
        name = self._name(key, suffix)
        if kind in self.cached_kinds:
            path = self.local.path(kind, key, suffix)
            if not path.is_file():
                self.local.write_with(kind, key, suffix, lambda tmp: self._get(kind, name, tmp))
            yield path
            return
        with self._scratch(suffix) as tmp:
            try:
                self._get(kind, name, tmp)
            except BlobNotFound:
                if not self.local.exists(kind, key, suffix):
                    raise
                # Kept in this server's folder before it used the database (the folder store
                # was the default on PostgreSQL too): move it there, so every server has it.
                old = self.local.path(kind, key, suffix)
                self._put(kind, name, old)
                try:
                    os.replace(old, tmp)
                except FileNotFoundError:  # another request of this server moved it first
                    self._get(kind, name, tmp)
            yield tmp

    def delete(self, kind: str, key: str, suffix: str = "") -> None:
        name = self._name(key, suffix)
        with self.engine.begin() as conn:  # the chunks go with it (ON DELETE CASCADE)
            conn.execute(delete(BlobRow).where(BlobRow.kind == kind, BlobRow.key == name))
        self.local.delete(kind, key, suffix)

    def evict(self, kind: str, key: str, suffix: str = "") -> None:
        if kind in self.cached_kinds:
            self.local.delete(kind, key, suffix)

    # -- the bytes ---------------------------------------------------------------------------

    @contextlib.contextmanager
    def _scratch(self, suffix: str) -> Iterator[Path]:
        with self.local.temp_file(suffix) as f:
            tmp = Path(f.name)
        try:
            yield tmp
        finally:
            tmp.unlink(missing_ok=True)

    def _put(self, kind: str, name: str, src: Path) -> bool:
        """Store the bytes of ``src`` under (kind, name) in one transaction -> whether this
        call stored them (False: the blob was there already)."""
        size = src.stat().st_size
        with self.engine.begin() as conn:
            claimed = conn.execute(
                pg_insert(BlobRow)
                .values(
                    kind=kind,
                    key=name,
                    size=size,
                    chunks=math.ceil(size / CHUNK),
                    created_at=utcnow(),
                )
                .on_conflict_do_nothing()
                .returning(BlobRow.key)
            ).first()
            if claimed is None:
                return False
            written = 0
            with open(src, "rb") as f:
                for seq, chunk in enumerate(iter(lambda: f.read(CHUNK), b"")):
                    conn.execute(
                        insert(BlobChunkRow), {"kind": kind, "key": name, "seq": seq, "data": chunk}
                    )
                    written += len(chunk)
            if written != size:  # the file changed under us: store nothing
                raise OSError(f"{src} changed while it was stored ({written} of {size} bytes)")
        return True

    def _get(self, kind: str, name: str, dest: Path) -> None:
        """Write the blob to ``dest`` (BlobNotFound if absent or not whole)."""
        # One snapshot for the row and every chunk: a delete committed meanwhile is not seen
        # half-way. One statement a chunk holds one chunk in memory (a cursor over them all
        # buffers several, each twice over as hex text).
        with self.engine.connect().execution_options(isolation_level="REPEATABLE READ") as conn:
            head = conn.execute(
                select(BlobRow.size, BlobRow.chunks).where(
                    BlobRow.kind == kind, BlobRow.key == name
                )
            ).first()
            if head is None:
                raise BlobNotFound(f"no {kind} blob {name}")
            size = 0
            with open(dest, "wb") as f:
                for seq in range(head.chunks):
                    data = conn.execute(
                        select(BlobChunkRow.data).where(
                            BlobChunkRow.kind == kind,
                            BlobChunkRow.key == name,
                            BlobChunkRow.seq == seq,
                        )
                    ).scalar()
                    if data is None:
                        break
                    f.write(data)
                    size += len(data)
                    del data
        if size != head.size:
            raise BlobNotFound(f"{kind} blob {name} is damaged: {size} of {head.size} bytes")
