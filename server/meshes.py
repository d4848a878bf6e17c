"""Meshes for the service: built-ins, content-addressed uploads, and an in-process LRU.

An upload is stored once per distinct byte string: its sha256 names the raw blob and (first
32 hex digits) the mesh id. It is parsed once; the processed arrays go to ``meshes/<id>.npz`` so
another process, or this one after a restart, loads arrays instead of parsing again.

Several servers may share the blobs and the metadata (PostgreSQL, ``blob_store=database``):
each keeps its own LRU, parsed-array folder and GPU cache, all keyed by content, and fills
them from the shared store on a miss. The mesh row is the truth: it is read on every
``mesh()``, so a mesh deleted through any server stops rendering on all of them at once, and a
server that finds the row gone drops what it cached.
"""

import contextlib
import dataclasses
import hashlib
import logging
import multiprocessing
import os
import threading
from collections import OrderedDict
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from renderer.errors import (
    ConflictError,
    GoneError,
    MeshError,
    NotFoundError,
    ShadeTableError,
)
from renderer.mesh import Mesh, builtins, load
from renderer.mesh.draft import COPY_VERSION, draft_mesh, needs_draft
from renderer.proc import background_worker, give_back_heap
from renderer.render.params import DRAFT_TRIANGLES
from server.settings import Settings
from server.storage import BlobStore, MeshRecord, MeshStore
from server.storage.blobs import check_key, missing_blob_hint
from server.storage.meshes import mesh_id_for

UPLOADS, ARRAYS = "uploads", "meshes"
#: a big mesh's draft copy is kept beside the mesh's arrays, under its content hash, named for
#: what made it: a copy made with other settings is not read (it is made again)
DRAFT_SUFFIX = f".draft-{DRAFT_TRIANGLES}-v{COPY_VERSION}.npz"
COPY_CHUNK = 1024 * 1024
log = logging.getLogger("shade_table.server")


class BuiltinMeshError(ConflictError):
    """Built-ins come with the program; only uploads can be deleted."""

    code = "builtin"


@dataclass(frozen=True)
class MeshInfo:
    """What the API says about a mesh (built-in or uploaded)."""

    id: str
    name: str
    format: str
    builtin: bool
    stats: dict
    size_bytes: int | None = None

    def to_dict(self) -> dict:
        return {
            "id": self.id,
            "name": self.name,
            "format": self.format,
            "builtin": self.builtin,
            **self.stats,
            "size_bytes": self.size_bytes,
        }


class MeshLRU:
    """Loaded Mesh objects by id, at most ``capacity`` of them and ``max_bytes`` of their
    arrays (``Mesh.nbytes``, counted as they were put), the least recently used dropped
    first; the newest is kept whatever its size (it is the one being drawn)."""

    def __init__(self, capacity: int, max_bytes: int):
        self.capacity = capacity
        self.max_bytes = max_bytes
        self._items: OrderedDict[str, tuple[Mesh, int]] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    @property
    def nbytes(self) -> int:
        return self._bytes

    def get(self, key: str) -> Mesh | None:
        with self._lock:
            item = self._items.get(key)
            if item is None:
                return None
            self._items.move_to_end(key)
            return item[0]

    def put(self, key: str, mesh: Mesh) -> None:
        if self.capacity <= 0:
            return
        with self._lock:
            self._pop(key)
            size = mesh.nbytes  # summed over the arrays: once
            self._items[key] = (mesh, size)
            self._bytes += size
            while len(self._items) > 1 and (
                len(self._items) > self.capacity or self._bytes > self.max_bytes
            ):
                self._pop(next(iter(self._items)))

    def discard(self, key: str) -> None:
        with self._lock:
            self._pop(key)

    def _pop(self, key: str) -> None:
        item = self._items.pop(key, None)
        if item is not None:
            self._bytes -= item[1]


class DraftCopies:
    """Simplified copies of big meshes for draft frames (``renderer.mesh.draft``), by GPU key.

    ``for_frame(mesh, key, draft)`` starts making a mesh's copy the first time any frame of it
    is asked for (the editor's first preview of an upload), so no request waits for a
    simplification (1-2 s at 330k triangles, 10 s at 1M): until the copy is ready a draft draws
    the mesh itself. The copies are made one at a time in a process of their own, at a lower
    CPU priority and killed with the server: the simplification holds the GIL (for 0.4-0.6 s
    at a time at 330k), which in the server's process would stall every request meanwhile. A
    copy that can't be made is logged and not tried again; its drafts draw the mesh.

    A copy made is stored (``blobs``, under the mesh's content hash): after a restart, or on
    another server of the same storage, it is read back (a few milliseconds) instead of being
    made again."""

    def __init__(self, capacity: int, max_bytes: int, blobs: BlobStore):
        self._ready = MeshLRU(capacity, max_bytes)
        self._started: dict[str, Future] = {}
        # re-entrant: a future already finished runs its callback (which takes it) at once
        self._lock = threading.RLock()
        self._blobs = blobs
        # reads, waits for and stores copies, one at a time, off the event loop
        self._thread = ThreadPoolExecutor(1, thread_name_prefix="shade-table-draft")
        self._pool: ProcessPoolExecutor | None = None

    def for_frame(self, mesh: Mesh, key: str, draft: bool) -> tuple[Mesh, str]:
        """What a frame of ``mesh`` draws: for a draft its copy once ready, else the mesh."""
        if not needs_draft(mesh):
            return mesh, key
        copy = self._ready.get(key)
        if copy is None:
            with self._lock:
                if key not in self._started:
                    self._started[key] = self._start(mesh, key)
            return mesh, key
        return (copy, f"{key}/draft") if draft else (mesh, key)

    def _start(self, mesh: Mesh, key: str) -> Future:
        future = self._thread.submit(self._stored_or_made, mesh, key)
        future.add_done_callback(lambda f: self._done(key, f))
        return future

    def _stored_or_made(self, mesh: Mesh, key: str) -> Mesh:
        """The copy stored earlier, else one made now (and stored)."""
        blobs = self._blobs if _blob_key(key) else None
        if blobs is not None:
            try:
                with blobs.local_file(ARRAYS, key, DRAFT_SUFFIX) as npz:
                    return Mesh.load_npz(npz)
            except FileNotFoundError:
                pass
            except MeshError:  # damaged: made again below, and replaced
                log.warning("the stored draft copy of mesh %s is damaged: making it again", key)
        copy = self._made(mesh)
        if blobs is not None:
            try:
                blobs.write_with(ARRAYS, key, DRAFT_SUFFIX, copy.save_npz)
            except Exception:  # the copy is still drawn; the next start makes it again
                log.exception("the draft copy of mesh %s could not be stored", key)
        return copy

    def _made(self, mesh: Mesh) -> Mesh:
        # the arrays only: feature edges are derived, and the copy makes its own
        arrays = dataclasses.replace(mesh, edges=None)
        try:
            future = self._process().submit(draft_mesh, arrays)
        except BrokenProcessPool:  # it died since the last copy, before anyone noticed
            self._pool = None
            future = self._process().submit(draft_mesh, arrays)
        return future.result()

    def _process(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                1,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=background_worker,
                initargs=(os.getpid(),),
            )
        return self._pool

    def _done(self, key: str, future: Future) -> None:
        try:
            self._ready.put(key, future.result())
        except BrokenProcessPool:
            # The process died under it (a crash in the simplifier, the OOM killer): this mesh
            # is not tried again (it may be what kills it); the next mesh gets a new process.
            log.warning("the draft process died making a copy of mesh %s; its drafts draw it", key)
            with self._lock:
                self._pool = None
            return
        except Exception:
            log.exception("no draft copy of mesh %s: its drafts draw the mesh itself", key)
            return
        with self._lock:  # a copy the LRU drops later is made again on its next frame
            self._started.pop(key, None)

    def close(self) -> None:
        self._thread.shutdown(wait=False, cancel_futures=True)
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)


def _blob_key(key: str) -> bool:
    """Whether a GPU key can name a blob: an upload's content hash can, a built-in's can't
    (none is big enough for a copy anyway)."""
    try:
        check_key(key)
    except ValueError:
        return False
    return True


class MeshService:
    def __init__(self, settings: Settings, store: MeshStore, blobs: BlobStore):
        self.settings = settings
        self.store = store
        self.blobs = blobs
        self.cache = MeshLRU(settings.mesh_cache_items, settings.mesh_cache_bytes)
        # the copies are ~30k triangles (a few MiB each): a small share of the same budget
        self.drafts = DraftCopies(settings.mesh_cache_items, settings.mesh_cache_bytes // 8, blobs)
        self._builtin_info: dict[str, MeshInfo] = {}
        self._parse_lock = threading.Lock()
        self._parsing: dict[str, threading.Lock] = {}

    # -- built-ins ---------------------------------------------------------------------------

    @staticmethod
    def builtin_names() -> list[str]:
        return list(builtins.BUILTINS)

    def _builtin(self, name: str):
        mesh = self.cache.get(f"builtin:{name}")
        if mesh is None:
            mesh = builtins.builtin(name)
            self.cache.put(f"builtin:{name}", mesh)
        return mesh

    def _builtin_meta(self, name: str) -> MeshInfo:
        info = self._builtin_info.get(name)
        if info is None:
            mesh = self._builtin(name)
            stats = {**mesh.stats(), "description": builtins.BUILTINS[name].description}
            info = MeshInfo(name, mesh.name or name, "builtin", True, stats)
            self._builtin_info[name] = info
        return info

    # -- queries -----------------------------------------------------------------------------

    def list(self) -> list[MeshInfo]:
        out = [self._builtin_meta(n) for n in self.builtin_names()]
        out += [self._info(r) for r in self.store.list()]
        return out

    def info(self, mesh_id: str) -> MeshInfo:
        if mesh_id in self.builtin_names():
            return self._builtin_meta(mesh_id)
        return self._info(self.store.get(mesh_id))

    @staticmethod
    def _info(r: MeshRecord) -> MeshInfo:
        return MeshInfo(r.id, r.name, r.format, False, r.stats, r.size_bytes)

    def mesh(self, mesh_id: str) -> tuple[Mesh, str]:
        """The Mesh for an id (built-in name or upload id) and its GPU cache key (the content
        hash, stored for uploads), from one look at the shared record; NotFoundError if
        unknown."""
        if not isinstance(mesh_id, str) or not mesh_id:
            raise ShadeTableError("must be a mesh id or built-in name", "mesh")
        if mesh_id in builtins.BUILTINS:
            return self._builtin(mesh_id), f"builtin:{mesh_id}"
        # one look at the record whatever is cached: another server may have deleted it
        mesh = self.cache.get(mesh_id)
        if mesh is not None:
            return mesh, self._recorded(self.store.content_hash, mesh_id)
        record = self._recorded(self.store.get, mesh_id)
        mesh = self._load_arrays(record)
        self.cache.put(mesh_id, mesh)
        return mesh, record.content_hash

    def _recorded(self, look_up, mesh_id: str):
        try:
            return look_up(mesh_id)
        except NotFoundError:
            self._forget(mesh_id)
            raise

    def _forget(self, mesh_id: str) -> None:
        """Drop this server's copies of a mesh that is gone from the shared metadata."""
        self.cache.discard(mesh_id)
        with contextlib.suppress(ValueError):  # not a well-formed id: nothing was cached
            self.blobs.evict(ARRAYS, mesh_id, ".npz")

    def _load_arrays(self, record: MeshRecord) -> Mesh:
        try:
            with self.blobs.local_file(ARRAYS, record.id, ".npz") as npz:
                return Mesh.load_npz(npz)
        except (MeshError, FileNotFoundError):
            # The arrays are missing or damaged: parse the stored upload again.
            self.blobs.evict(ARRAYS, record.id, ".npz")
        try:
            with self.blobs.local_file(UPLOADS, record.sha256) as raw:
                mesh = self._parse(raw, record.filename)
        except FileNotFoundError:
            hint = missing_blob_hint(self.settings.blob_store, self.settings.shared_database)
            raise GoneError(
                f"the stored data of mesh {record.id!r} is missing: {hint}", "mesh"
            ) from None
        self.blobs.write_with(ARRAYS, record.id, ".npz", mesh.save_npz)
        return mesh

    # -- uploads -----------------------------------------------------------------------------

    def _parse(self, path: Path, filename: str) -> Mesh:
        return load(path, filename, limits=self.settings.mesh_limits())

    def ingest(self, source: BinaryIO, filename: str) -> tuple[MeshInfo, bool]:
        """Store an uploaded file (a readable binary stream) -> (info, created).

        Runs in a worker thread: hashing, parsing and writing are blocking.
        """
        suffix = Path(filename).suffix.lower()[:16]
        h = hashlib.sha256()
        size = 0
        with self.blobs.temp_file(suffix) as tmp:
            tmp_path = Path(tmp.name)
            try:
                while chunk := source.read(COPY_CHUNK):
                    h.update(chunk)
                    size += len(chunk)
                    tmp.write(chunk)
            except BaseException:
                tmp.close()
                tmp_path.unlink(missing_ok=True)
                raise
        try:
            if size == 0:
                raise MeshError("the uploaded file is empty", "file")
            sha = h.hexdigest()
            mesh_id = mesh_id_for(sha)
            existing = self.store.find(mesh_id)
            if existing is not None:
                return self._info(existing), False
            # One parse per distinct upload, even when the same file arrives twice at once.
            with self._parse_lock:
                lock = self._parsing.setdefault(mesh_id, threading.Lock())
            with lock:
                existing = self.store.find(mesh_id)
                if existing is not None:
                    return self._info(existing), False
                mesh = self._parse(tmp_path, filename)
                self.blobs.write_with(ARRAYS, mesh_id, ".npz", mesh.save_npz)
                self.blobs.adopt(tmp_path, UPLOADS, sha)
                stats = mesh.stats()
                record = MeshRecord(
                    id=mesh_id,
                    sha256=sha,
                    name=mesh.name or Path(filename).stem or mesh_id,
                    filename=Path(filename).name or f"upload{suffix}",
                    format=mesh.format or suffix.lstrip("."),
                    size_bytes=size,
                    content_hash=mesh.content_hash(),
                    stats=stats,
                    created_at=None,
                )
                record, created = self.store.add(record)
                self.cache.put(mesh_id, mesh)
                return self._info(record), created
        finally:
            tmp_path.unlink(missing_ok=True)
            with self._parse_lock:
                self._parsing.pop(mesh_id if size else "", None)
            # A parse's temporaries are many arrays below glibc's mmap threshold: freed, they
            # stay in the heap (a 500k-triangle OBJ: 129 -> 204 MB after the mesh was
            # dropped, 147 MB after a trim), so the server's RSS only ever rose
            give_back_heap()

    def delete(self, mesh_id: str) -> None:
        if mesh_id in self.builtin_names():
            raise BuiltinMeshError(f"{mesh_id!r} is a built-in mesh and can't be deleted", "id")
        record = self.store.delete(mesh_id)
        self.cache.discard(mesh_id)
        self.blobs.delete(ARRAYS, record.id, ".npz")
        self.blobs.delete(UPLOADS, record.sha256)
        # (another upload of the same content, if any, makes it again when it is drawn)
        self.blobs.delete(ARRAYS, record.content_hash, DRAFT_SUFFIX)
