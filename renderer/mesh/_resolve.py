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

from renderer.errors import LimitError


class ContainedResolver(Resolver):
    """A trimesh resolver over ``files`` (relative posix names → bytes or a loader)."""

    def __init__(
        self,
        files: Mapping[str, bytes | Callable[[], bytes]],
        base: str = "",
        max_bytes: int | None = None,
    ):
        self.files = dict(files)
        self.base = base.strip("/")
        self.max_bytes = max_bytes
        self.read_bytes = 0
        self.missing: list[str] = []
        self._lower = {k.lower(): k for k in self.files}
        self._by_name: dict[str, str] = {}
        for key in sorted(self.files, key=lambda k: (k.count("/"), k)):
            self._by_name.setdefault(posixpath.basename(key).lower(), key)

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
        value = self.files[found]
        data = value() if callable(value) else value
        self.read_bytes += len(data)
        if self.max_bytes is not None and self.read_bytes > self.max_bytes:
            raise LimitError(
                f"the model and the files it references exceed {self.max_bytes:,} bytes", "file"
            )
        return bytes(data)

    def write(self, name, data):
        raise PermissionError("mesh resolvers are read-only")

    def namespaced(self, namespace):
        base = posixpath.normpath(posixpath.join(self.base, namespace))
        return ContainedResolver(self.files, base, self.max_bytes)

    def keys(self):
        return list(self.files)


class DirectoryResolver(ContainedResolver):
    """Files in and below ``directory``, looked up by name when asked for (nothing is indexed).

    The name fallback looks only in ``directory`` itself; symlinks out of it are not followed.
    """

    def __init__(self, directory: Path, max_bytes: int | None = None):
        super().__init__({}, "", max_bytes)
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
                    self.files[rel] = path.read_bytes
                    return rel
        return None

    def namespaced(self, namespace):
        return DirectoryResolver(self.root / namespace, self.max_bytes)


def directory_resolver(directory: Path, max_bytes: int) -> DirectoryResolver:
    return DirectoryResolver(directory, max_bytes)
