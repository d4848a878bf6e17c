"""A zip upload: the model inside it, and its other members as a resolver.

A member's header may lie about its size: one that said 4 KB inflated to 1 GiB, all of it at
every read (``ZipFile.read`` inflates in one call and trims afterwards), once per ``map_Kd``
that named it. Members are read here in 1 MiB steps, never more than the byte budget has left
plus one byte, each at most once per load (``Reads`` keeps the bytes), with the deadline
checked between steps.
"""

from __future__ import annotations

import io
import posixpath
import zipfile
import zlib

from renderer.errors import LimitError, MeshError
from renderer.mesh._resolve import ContainedResolver, Reads

#: inside a zip, the model file is the first of these kinds found (shallowest path first)
MODEL_PRIORITY = ["glb", "gltf", "obj", "ply", "off", "stl"]
_STEP = 1024 * 1024


def unzip(data: bytes, name: str, limits, deadline=None):
    """(the model's bytes, its name inside the zip, a resolver over the other members)."""
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        infos = [
            i
            for i in archive.infolist()
            if not i.is_dir()
            and not i.filename.startswith("__MACOSX/")
            and not posixpath.basename(i.filename).startswith(".")
        ]
    except (zipfile.BadZipFile, ValueError, OSError, EOFError):
        raise MeshError("zip: not a readable zip archive", "file") from None
    total = sum(i.file_size for i in infos)
    if total > limits.max_bytes:
        raise LimitError(
            f"zip: unpacks to {total:,} bytes, over the limit of {limits.max_bytes:,}", "file"
        )
    models = [i for i in infos if extension(i.filename) in MODEL_PRIORITY]
    if not models:
        raise MeshError(
            f"zip: no mesh file inside (looked for {', '.join(MODEL_PRIORITY)})", "file"
        )
    models.sort(
        key=lambda i: (
            MODEL_PRIORITY.index(extension(i.filename)),
            i.filename.count("/"),
            i.filename,
        )
    )
    model = models[0]
    files = {posixpath.normpath(i.filename): _reader(archive, i, limits, deadline) for i in infos}
    reads = Reads(limits.max_bytes, deadline)
    key = posixpath.normpath(model.filename)
    resolver = ContainedResolver(files, posixpath.dirname(key), reads=reads)
    return resolver.read(key), model.filename, resolver


def _reader(archive: zipfile.ZipFile, info: zipfile.ZipInfo, limits, deadline):
    def read(cap: int | None) -> bytes:
        cap = limits.max_bytes if cap is None else cap
        out = io.BytesIO()
        try:
            with archive.open(info) as member:
                while piece := member.read(min(_STEP, cap + 1 - out.tell())):
                    if deadline is not None:
                        deadline.check()
                    out.write(piece)
                    if out.tell() > cap:
                        raise LimitError(
                            f"zip: {info.filename} inflates to more than the {cap:,} bytes left "
                            f"of the limit of {limits.max_bytes:,} (its header says "
                            f"{info.file_size:,})",
                            "file",
                        )
        except (
            zipfile.BadZipFile,
            zlib.error,
            NotImplementedError,
            RuntimeError,
            ValueError,
            OSError,
            EOFError,
        ):
            raise MeshError(
                f"zip: {info.filename} is damaged (its data does not match its header: "
                "a bad checksum or size, or an unsupported compression or encryption)",
                "file",
            ) from None
        return out.getvalue()

    return read


def extension(name: str) -> str:
    """The lower-case extension of a file name (posix or Windows path), or ""."""
    base = posixpath.basename(name.replace("\\", "/")).lower()
    return base.rsplit(".", 1)[1] if "." in base else ""
