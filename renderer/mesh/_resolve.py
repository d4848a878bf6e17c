"""Where a model's referenced files (MTL, textures, glTF buffers) come from.

Every resolver stays inside its root: a reference is normalised, ``..`` may not climb out of
the root and absolute paths are not followed. A reference that misses falls back to a file of
the same name (case-insensitive) elsewhere in the root — Windows exporters write
``C:\\Users\\me\\textures\\wood.png`` — which still never leaves the root. Misses are recorded
so ``load`` can warn about them.
"""

from __future__ import annotations

import posixpath
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from urllib.parse import unquote

from trimesh.resolvers import Resolver

from renderer.errors import LimitError, ShadeTableError


class Reads:
    """What every resolver of one load shares, namespaced copies included: the bytes read so
    far against ``max_bytes``, each file's bytes (read at most once however often it is
    referenced), what was missing or unreadable, and the first limit hit (trimesh swallows
    exceptions from a texture reference; ``load`` raises it again afterwards)."""

    def __init__(self, max_bytes: int | None = None, deadline=None):
        self.max_bytes = max_bytes
        self.deadline = deadline
        self.read_bytes = 0
        self.cache: dict[str, bytes] = {}
        self.missing: list[str] = []
        self.unreadable: list[str] = []
        self.limit_error: LimitError | None = None

    def remaining(self) -> int | None:
        return None if self.max_bytes is None else max(self.max_bytes - self.read_bytes, 0)

    def charge(self, name: str, data: bytes) -> None:
        self.read_bytes += len(data)
        if self.max_bytes is not None and self.read_bytes > self.max_bytes:
            raise LimitError(
                f"the model and the files it references exceed {self.max_bytes:,} bytes "
                f"(at {name!r})",
                "file",
            )


#: a file's bytes: the bytes themselves, or a reader given the most bytes the budget has left
#: (None: no cap) that returns no more than one byte past them (``Reads.charge`` refuses it)
Source = bytes | Callable[[int | None], bytes]


class ContainedResolver(Resolver):
    """A trimesh resolver over ``files`` (relative posix names → a :data:`Source`)."""

    def __init__(
        self,
        files: Mapping[str, Source],
        base: str = "",
        max_bytes: int | None = None,
        reads: Reads | None = None,
    ):
        self.files = dict(files)
        self.base = base.strip("/")
        self.reads = reads if reads is not None else Reads(max_bytes)
        self._lower = {k.lower(): k for k in self.files}
        self._by_name: dict[str, str] = {}
        for key in sorted(self.files, key=lambda k: (k.count("/"), k)):
            self._by_name.setdefault(posixpath.basename(key).lower(), key)

    @property
    def missing(self) -> list[str]:
        return self.reads.missing

    @property
    def read_bytes(self) -> int:
        return self.reads.read_bytes

    def _find(self, name: str) -> str | None:
        for raw in dict.fromkeys([name, unquote(name)]):
            ref = raw.replace("\\", "/").strip()
            if ref.startswith("./"):
                ref = ref[2:]
            absolute = ref.startswith("/") or re.match(r"^[A-Za-z]:/", ref) is not None
            if not absolute:
                joined = posixpath.normpath(posixpath.join(self.base, ref))
                if not (joined == ".." or joined.startswith("../")):
                    hit = self._lower.get(joined.lower())
                    if hit is not None:
                        return hit
            hit = self._by_name.get(posixpath.basename(ref).lower())
            if hit is not None:
                return hit
        return None

    def get(self, key: str) -> bytes:
        found = self._find(str(key))
        if found is None:
            if key not in self.missing:
                self.missing.append(str(key))
            raise FileNotFoundError(f"{key!r} not found")
        try:
            return self.read(found)
        except LimitError as exc:
            if self.reads.limit_error is None:
                self.reads.limit_error = exc
            raise
        except ShadeTableError as exc:
            if exc.message not in self.reads.unreadable:
                self.reads.unreadable.append(exc.message)
            raise

    def read(self, found: str) -> bytes:
        """The bytes of ``files[found]``, read once per load, within the byte budget."""
        reads = self.reads
        if found in reads.cache:
            return reads.cache[found]
        if reads.deadline is not None:
            reads.deadline.check()
        value = self.files[found]
        data = bytes(value(reads.remaining()) if callable(value) else value)
        reads.charge(found, data)
        reads.cache[found] = data
        return data

    def write(self, name, data):
        raise PermissionError("mesh resolvers are read-only")

    def namespaced(self, namespace):
        base = posixpath.normpath(posixpath.join(self.base, namespace))
        return ContainedResolver(self.files, base, reads=self.reads)

    def keys(self):
        return list(self.files)


class DirectoryResolver(ContainedResolver):
    """Files in and below ``directory``, looked up by name when asked for (nothing is indexed).

    The name fallback looks only in ``directory`` itself; symlinks out of it are not followed.
    """

    def __init__(self, directory: Path, max_bytes: int | None = None, reads: Reads | None = None):
        super().__init__({}, "", max_bytes, reads)
        self.root = Path(directory).resolve()

    def _find(self, name: str) -> str | None:
        for raw in dict.fromkeys([name, unquote(name)]):
            ref = raw.replace("\\", "/").strip()
            absolute = ref.startswith("/") or re.match(r"^[A-Za-z]:/", ref) is not None
            candidates = [] if absolute else [posixpath.normpath(ref)]
            candidates.append(posixpath.basename(ref))
            for rel in candidates:
                if not rel or rel == ".." or rel.startswith("../"):
                    continue
                path = (self.root / rel).resolve()
                if path.is_relative_to(self.root) and path.is_file():
                    self.files[rel] = _file_reader(path)
                    return rel
        return None

    def namespaced(self, namespace):
        return DirectoryResolver(self.root / namespace, reads=self.reads)


def _file_reader(path: Path) -> Callable[[int | None], bytes]:
    def read(cap: int | None) -> bytes:
        with open(path, "rb") as f:
            return f.read() if cap is None else f.read(cap + 1)

    return read


def directory_resolver(directory: Path, reads: Reads) -> DirectoryResolver:
    return DirectoryResolver(directory, reads=reads)
