"""Material textures: each distinct image decoded once per load, at a bounded size.

trimesh hands over lazily opened Pillow images, one per material even when forty materials
name one PNG; decoding each was forty 64 MiB copies of one 4096² image. Here an image is
known by its object, then by a hash of its encoded bytes, and decoded once; every material
using it gets the same array. Its size is read from the header before any pixel is decoded:
over ``max_texture_pixels`` (after a JPEG's reduced decode) is refused, over
``max_texture_size`` scaled down with a warning, and all of a mesh's distinct textures
together may not exceed ``max_texture_bytes``.
"""

from __future__ import annotations

import hashlib
import io
import warnings

import numpy as np

from renderer.errors import LimitError, ShadeTableError


class Textures:
    def __init__(self, fmt: str, limits, notes: list[str], deadline=None):
        self.fmt = fmt
        self.limits = limits
        self.notes = notes
        self.deadline = deadline
        self.bytes = 0  # the distinct textures kept so far
        self._by_id: dict[int, np.ndarray | None] = {}
        self._by_digest: dict[str, np.ndarray | None] = {}
        self._images: list = []  # keeps every image seen alive, so its id stays its own

    def get(self, image, material: str) -> np.ndarray | None:
        """The (h, w, 4) uint8 array for a Pillow image, shared by every material using it;
        None (with a note) when it can't be decoded."""
        if id(image) in self._by_id:
            return self._by_id[id(image)]
        self._images.append(image)
        encoded = _encoded(image)
        digest = None
        if encoded is not None:
            h = hashlib.sha256(encoded)
            h.update(f"\0{image.size}:{image.mode}".encode())
            digest = h.hexdigest()
        if digest is not None and digest in self._by_digest:
            texture = self._by_digest[digest]
        else:
            texture = self._decode(_private(image, encoded), material)
            if digest is not None:
                self._by_digest[digest] = texture
        self._by_id[id(image)] = texture
        return texture

    def _decode(self, image, material: str) -> np.ndarray | None:
        from PIL import Image

        if self.deadline is not None:
            self.deadline.check()
        limits = self.limits
        try:
            w, h = image.size
            side, original = limits.max_texture_size, max(w, h)
            if original > side and image.format == "JPEG":
                # a JPEG decodes at 1/2, 1/4 or 1/8 for almost nothing: never the full size
                image.draft("RGB", (max(w * side // max(w, h), 1), max(h * side // max(w, h), 1)))
                w, h = image.size
            if w * h > limits.max_texture_pixels:
                raise LimitError(
                    f"{self.fmt}: the texture of material {material!r} is {w:,}×{h:,} "
                    f"({w * h:,} pixels), over the limit of {limits.max_texture_pixels:,} "
                    "pixels for one texture",
                    "file",
                )
            scale = min(1.0, side / max(w, h, 1))
            kept = max(round(w * scale), 1) * max(round(h * scale), 1) * 4
            if self.bytes + kept > limits.max_texture_bytes:
                raise LimitError(
                    f"{self.fmt}: the textures need {self.bytes + kept:,} bytes (material "
                    f"{material!r} adds {kept:,}), over the limit of "
                    f"{limits.max_texture_bytes:,} bytes for one mesh",
                    "file",
                )
            with warnings.catch_warnings():
                warnings.simplefilter("error", Image.DecompressionBombWarning)
                if image.mode in ("1", "P", "PA"):
                    image = image.convert("RGBA")  # resizing a palette would pick, not blend
                if scale < 1.0:
                    image.thumbnail((side, side))
                texture = _rgba(image)
            if original > side:
                self.notes.append(
                    f"texture of {material!r} was {original}px: scaled down to {side}px"
                )
        except ShadeTableError:
            raise
        except MemoryError as exc:
            raise LimitError(
                f"{self.fmt}: the texture of material {material!r} needs more memory than is "
                "available",
                "file",
            ) from exc
        except Exception as exc:  # truncated, unsupported or a bomb: render without it
            self.notes.append(
                f"texture of {material!r} could not be decoded ({_reason(exc)}); ignored"
            )
            return None
        self.bytes += texture.nbytes
        return texture


def _rgba(image, band: int = 256) -> np.ndarray:
    """(h, w, 4) uint8, converted a band of rows at a time: ``np.asarray(image.convert(...))``
    holds the decoded image, its RGBA copy and two copies of its bytes at once (4× the
    texture); this holds the decoded image, the array and one band."""
    w, h = image.size
    out = np.empty((h, w, 4), dtype=np.uint8)
    for y in range(0, h, band):
        rows = image.crop((0, y, w, min(y + band, h))).convert("RGBA")
        out[y : y + rows.size[1]] = np.frombuffer(rows.tobytes(), np.uint8).reshape(-1, w, 4)
    return out


def _encoded(image) -> bytes | None:
    """The encoded bytes behind a lazily opened image (None once it is decoded)."""
    getvalue = getattr(getattr(image, "fp", None), "getvalue", None)
    return None if getvalue is None else getvalue()


def _private(image, encoded: bytes | None):
    """A fresh lazy copy to decode, so the pixels don't stay in trimesh's material (alive
    until the load ends) beside the array made from them."""
    if encoded is None:
        return image
    from PIL import Image

    try:
        return Image.open(io.BytesIO(encoded))
    except Exception:  # trimesh opened it; if a second open fails, decode trimesh's own
        return image


def _reason(exc: Exception) -> str:
    """A Pillow failure in words (its own texts say "image file is truncated (3 bytes not
    processed)", "cannot identify image file <_io.BytesIO object at 0x7f...>")."""
    text = str(exc)
    if "truncated" in text:
        return "the image data is cut short"
    if "decompression bomb" in text.lower():
        return "too many pixels for its file size"
    return "damaged or in a format Pillow can't read"
