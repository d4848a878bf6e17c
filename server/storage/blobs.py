"""A content-addressed blob folder under the data directory.

Layout: ``<root>/<kind>/<key[:2]>/<key><suffix>``. Writes go to a temporary file in the same
folder, are fsynced and then ``os.replace``d into place, so a reader (or a second process) sees
either nothing or the whole file, and a crash mid-write leaves at most a stray temp file.
"""

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path


class BlobStore:
    def __init__(self, root: Path):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.tmp = self.root / "tmp"
        self.tmp.mkdir(exist_ok=True)

    def path(self, kind: str, key: str, suffix: str = "") -> Path:
        if not key or not all(c.isalnum() or c in "-_" for c in key):
            raise ValueError(f"bad blob key {key!r}")
        return self.root / kind / key[:2] / f"{key}{suffix}"

    def exists(self, kind: str, key: str, suffix: str = "") -> bool:
        return self.path(kind, key, suffix).is_file()

    def temp_file(self, suffix: str = ""):
        """A named temp file on the blob volume, so ``adopt`` is a rename, not a copy."""
        return tempfile.NamedTemporaryFile(dir=self.tmp, suffix=suffix, delete=False)

    def adopt(self, tmp_path: Path, kind: str, key: str, suffix: str = "") -> Path:
        """Move a finished temp file into place (atomic; an existing blob is kept)."""
        dest = self.path(kind, key, suffix)
        dest.parent.mkdir(parents=True, exist_ok=True)
        if dest.exists():
            Path(tmp_path).unlink(missing_ok=True)
        else:
            os.replace(tmp_path, dest)
        return dest

    def write_with(self, kind: str, key: str, suffix: str, writer: Callable[[Path], None]) -> Path:
        """Call ``writer(temp_path)`` then move the result into place atomically."""
        dest = self.path(kind, key, suffix)
        dest.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=dest.parent, prefix=".tmp-", suffix=suffix)
        os.close(fd)
        tmp = Path(name)
        try:
            writer(tmp)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            os.replace(tmp, dest)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return dest

    def delete(self, kind: str, key: str, suffix: str = "") -> None:
        with contextlib.suppress(FileNotFoundError):
            self.path(kind, key, suffix).unlink()
