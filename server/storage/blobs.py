"""The blob store: bytes by ``(kind, key, suffix)``, written whole or not at all.

``BlobStore`` is the interface the services use; it has two backends. ``FolderBlobStore`` (here,
the embedded default) keeps files under the data directory; ``DatabaseBlobStore``
(``server/storage/dbblobs.py``, ``SHADE_TABLE_BLOB_STORE=database``) keeps them in PostgreSQL so
several servers share them, with a local folder as this server's cache. Keys are content
addresses (an upload's sha256, a mesh id derived from it): the bytes under a key never change,
so a cached copy is never stale, only possibly no longer wanted.

Folder layout: ``<root>/<kind>/<key[:2]>/<key><suffix>``. Writes go to a temporary file (an
upload in ``<root>/tmp/``, a derived file next to its destination), are fsynced,
``os.replace``d into place, and the folder is fsynced, so once a write returns it survives a
crash or power loss, and a reader (or a second process) sees either nothing or the whole file.

Temp files are named ``.tmp-<host>-<pid>-…``: a process killed mid-write leaves one behind,
and ``clean_temp`` (run at start-up) removes those whose process is gone, without touching
the in-flight files of another live server sharing the folder. Files of another host are
removed only once they are a day old.
"""

import contextlib
import os
import re
import socket
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager
from pathlib import Path
from typing import IO, Protocol

TEMP_PREFIX = ".tmp-"
FOREIGN_TEMP_AGE_S = 24 * 3600
_HOST = re.sub(r"[^A-Za-z0-9]", "", socket.gethostname())[:32] or "host"
_TEMP_NAME = re.compile(r"^\.tmp-([A-Za-z0-9]*)-(\d+)-")


def _temp_prefix() -> str:
    return f"{TEMP_PREFIX}{_HOST}-{os.getpid()}-"


def fsync_dir(path: Path) -> None:
    """Make a rename or a new entry in ``path`` durable (a no-op where folders can't be
    opened, as on Windows)."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


class BlobNotFound(FileNotFoundError):
    """No blob under this key (or a damaged one, which counts as none)."""


def check_key(key: str) -> str:
    if not key or not all(c.isalnum() or c in "-_" for c in key):
        raise ValueError(f"bad blob key {key!r}")
    return key


def missing_blob_hint(blob_store: str, shared_database: bool) -> str:
    """What to do about a blob the database names but this server can't read, naming the
    setting: on a shared database the usual cause is servers that each keep their own folder."""
    if blob_store == "folder" and shared_database:
        return (
            "this server keeps uploads in its own folder (SHADE_TABLE_BLOB_STORE=folder), so it "
            "can't see those made through another server on the same database: run every "
            "server with SHADE_TABLE_BLOB_STORE=database (the default with PostgreSQL), then "
            "upload it again"
        )
    return (
        f"it is gone from this server's blob store (SHADE_TABLE_BLOB_STORE={blob_store}): "
        "upload it again"
    )


class BlobStore(Protocol):
    """What the services need from a blob store, whichever backend holds the bytes."""

    def exists(self, kind: str, key: str, suffix: str = "") -> bool: ...

    def temp_file(self, suffix: str = "") -> IO[bytes]:
        """A named temp file on local disk to spool an upload into, for ``adopt``."""
        ...

    def adopt(self, tmp_path: Path, kind: str, key: str, suffix: str = "") -> object:
        """Store a finished temp file under the key (it is used up: moved or deleted). An
        existing blob is kept: keys are content addresses."""
        ...

    def write_with(
        self, kind: str, key: str, suffix: str, writer: Callable[[Path], None]
    ) -> object:
        """Call ``writer(temp_path)``, then store what it wrote under the key."""
        ...

    def local_file(self, kind: str, key: str, suffix: str = "") -> AbstractContextManager[Path]:
        """``with store.local_file(...) as path``: the blob as a local file, for as long as
        the block runs. ``BlobNotFound`` if there is none."""
        ...

    def delete(self, kind: str, key: str, suffix: str = "") -> None: ...

    def evict(self, kind: str, key: str, suffix: str = "") -> None:
        """Drop this server's cached copy only (the blob stays for the others)."""
        ...

    def clean_temp(self) -> list[Path]: ...


class FolderBlobStore:
    """Blobs as files under one folder (the data directory's ``blobs/``)."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.tmp = self.root / "tmp"
        self.tmp.mkdir(exist_ok=True)

    def path(self, kind: str, key: str, suffix: str = "") -> Path:
        return self.root / kind / key[:2] / f"{check_key(key)}{suffix}"

    def exists(self, kind: str, key: str, suffix: str = "") -> bool:
        return self.path(kind, key, suffix).is_file()

    def temp_file(self, suffix: str = ""):
        """A named temp file on the blob volume, so ``adopt`` is a rename, not a copy."""
        return tempfile.NamedTemporaryFile(
            dir=self.tmp, prefix=_temp_prefix(), suffix=suffix, delete=False
        )

    def adopt(self, tmp_path: Path, kind: str, key: str, suffix: str = "") -> Path:
        """Move a finished temp file into place (atomic and durable; an existing blob is
        kept)."""
        dest = self.path(kind, key, suffix)
        self._make_parent(dest)
        if dest.exists():
            Path(tmp_path).unlink(missing_ok=True)
        else:
            _fsync_file(Path(tmp_path))
            os.replace(tmp_path, dest)
            fsync_dir(dest.parent)
        return dest

    def write_with(self, kind: str, key: str, suffix: str, writer: Callable[[Path], None]) -> Path:
        """Call ``writer(temp_path)`` then move the result into place atomically and durably."""
        dest = self.path(kind, key, suffix)
        self._make_parent(dest)
        fd, name = tempfile.mkstemp(dir=dest.parent, prefix=_temp_prefix(), suffix=suffix)
        os.close(fd)
        tmp = Path(name)
        try:
            writer(tmp)
            _fsync_file(tmp)
            os.replace(tmp, dest)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        fsync_dir(dest.parent)
        return dest

    def _make_parent(self, dest: Path) -> None:
        """Create ``<kind>/<xx>/`` if needed, durably: a new folder is an entry in its parent."""
        for folder in (dest.parent.parent, dest.parent):
            if not folder.is_dir():
                folder.mkdir(parents=True, exist_ok=True)
                fsync_dir(folder.parent)

    @contextlib.contextmanager
    def local_file(self, kind: str, key: str, suffix: str = "") -> Iterator[Path]:
        path = self.path(kind, key, suffix)
        if not path.is_file():
            raise BlobNotFound(f"no {kind} blob {key}{suffix}")
        yield path

    def delete(self, kind: str, key: str, suffix: str = "") -> None:
        with contextlib.suppress(FileNotFoundError):
            self.path(kind, key, suffix).unlink()

    def evict(self, kind: str, key: str, suffix: str = "") -> None:
        """Nothing to do: these files are the store itself, not a cache of another."""

    def clean_temp(self) -> list[Path]:
        """Remove temp files left by killed processes -> the paths removed. Run at start-up."""
        removed = []
        now = time.time()
        candidates = [p for p in self.tmp.iterdir() if p.is_file()]
        candidates += list(self.root.glob(f"*/*/{TEMP_PREFIX}*"))
        for p in candidates:
            m = _TEMP_NAME.match(p.name)
            if m and m.group(1) == _HOST:
                stale = not _process_alive(int(m.group(2)))
            else:  # another host's, or named before temp names carried their owner
                try:
                    stale = now - p.stat().st_mtime > FOREIGN_TEMP_AGE_S or not m
                except FileNotFoundError:
                    continue
            if stale:
                with contextlib.suppress(FileNotFoundError):
                    p.unlink()
                    removed.append(p)
        return removed
