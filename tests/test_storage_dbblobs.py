"""The PostgreSQL blob store on its own: bytes round-trip in chunks without being held whole in
memory, the same key written twice at once is stored once, the local cache of parsed arrays
fills on a miss and goes with a delete."""

import hashlib
import os
import threading

import pytest

from server.storage import BlobNotFound, DatabaseBlobStore, FolderBlobStore, make_engine
from server.storage.dbblobs import CHUNK
from tests.procmem import PeakGrowth

MiB = 1024 * 1024


@pytest.fixture
def store(pg_url, tmp_path):
    engine = make_engine(pg_url)
    yield DatabaseBlobStore(engine, FolderBlobStore(tmp_path / "local"), cached_kinds={"meshes"})
    engine.dispose()


def _random_file(path, size: int) -> str:
    h = hashlib.sha256()
    with open(path, "wb") as f:
        for left in range(size, 0, -MiB):
            block = os.urandom(min(MiB, left))
            h.update(block)
            f.write(block)
    return h.hexdigest()


def _sha(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(MiB):
            h.update(block)
    return h.hexdigest()


@pytest.mark.postgres
def test_a_large_blob_streams_in_and_out_in_chunks(store, tmp_path):
    size = 48 * MiB + 12345  # a partial last chunk
    src = tmp_path / "upload.bin"
    sha = _random_file(src, size)
    with PeakGrowth(os.getpid()) as put:
        store.adopt(src, "uploads", sha)
    assert not src.exists() and store.exists("uploads", sha)
    with PeakGrowth(os.getpid()) as get, store.local_file("uploads", sha) as path:
        assert path.stat().st_size == size and _sha(path) == sha
    assert not path.exists(), "an uncached kind leaves no local copy"
    # A whole blob in memory would be 48 MiB; a chunk or two is what streaming costs.
    assert put.kib < 16 * 1024 and get.kib < 16 * 1024, (put.kib, get.kib)
    with store.engine.connect() as conn:
        from sqlalchemy import text

        chunks = conn.execute(
            text(
                "SELECT count(*), max(length(data)) FROM blob_chunks "
                "WHERE kind = 'uploads' AND key = :k"
            ),
            {"k": sha},
        ).one()
    assert tuple(chunks) == (49, CHUNK)
    store.delete("uploads", sha)
    assert not store.exists("uploads", sha)
    with pytest.raises(BlobNotFound), store.local_file("uploads", sha):
        pass


@pytest.mark.postgres
def test_the_same_key_written_at_once_is_stored_once(store, tmp_path):
    key = hashlib.sha256(os.urandom(16)).hexdigest()
    sources = []
    for i in range(4):
        sources.append(tmp_path / f"copy{i}")
        sources[-1].write_bytes(b"same bytes " * 300_000)  # ~3 MiB: several chunks each
    errors = []

    def put(src):
        try:
            store.adopt(src, "uploads", key)
        except Exception as e:
            errors.append(e)

    threads = [threading.Thread(target=put, args=(s,)) for s in sources]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert errors == []
    with store.local_file("uploads", key) as path:
        assert path.read_bytes() == b"same bytes " * 300_000
    store.delete("uploads", key)


@pytest.mark.postgres
def test_cached_kinds_fill_the_local_folder_on_a_miss(store, tmp_path, pg_url):
    key = hashlib.sha256(os.urandom(16)).hexdigest()[:32]
    store.write_with("meshes", key, ".npz", lambda p: p.write_bytes(b"arrays"))
    local = store.local.path("meshes", key, ".npz")
    assert local.read_bytes() == b"arrays"
    # Another server: its own folder, the same database.
    engine = make_engine(pg_url)
    other = DatabaseBlobStore(engine, FolderBlobStore(tmp_path / "other"), {"meshes"})
    try:
        with other.local_file("meshes", key, ".npz") as path:
            assert path.read_bytes() == b"arrays"
        assert path.is_file(), "kept as this server's cache"
        other.evict("meshes", key, ".npz")
        assert not path.exists() and store.exists("meshes", key, ".npz")
        store.delete("meshes", key, ".npz")
        with pytest.raises(BlobNotFound), other.local_file("meshes", key, ".npz"):
            pass
        assert not local.exists()
    finally:
        engine.dispose()


@pytest.mark.postgres
def test_an_empty_blob_is_a_blob(store, tmp_path):
    key = hashlib.sha256(os.urandom(16)).hexdigest()
    store.write_with("uploads", key, "", lambda p: p.write_bytes(b""))
    with store.local_file("uploads", key) as path:
        assert path.read_bytes() == b""
    store.delete("uploads", key)


def test_the_database_store_needs_postgresql(tmp_path):
    engine = make_engine(f"sqlite:///{tmp_path / 'x.db'}")
    try:
        with pytest.raises(ValueError, match="needs PostgreSQL, not sqlite"):
            DatabaseBlobStore(engine, FolderBlobStore(tmp_path / "blobs"))
    finally:
        engine.dispose()


@pytest.mark.postgres
def test_an_upload_kept_in_the_folder_before_the_database_moves_there_when_read(store, pg_url):
    """A server on PostgreSQL that kept the folder store (the old default) and now uses the
    database still has its uploads: the first read stores each in the database, for all."""
    key = hashlib.sha256(os.urandom(16)).hexdigest()
    store.local.write_with("uploads", key, "", lambda p: p.write_bytes(b"old upload"))
    assert not store.exists("uploads", key)
    with store.local_file("uploads", key) as path:
        assert path.read_bytes() == b"old upload"
    assert store.exists("uploads", key) and not store.local.exists("uploads", key)
    with store.local_file("uploads", key) as path:  # now from the database
        assert path.read_bytes() == b"old upload"
    store.delete("uploads", key)
    with pytest.raises(BlobNotFound), store.local_file("uploads", key):
        pass
