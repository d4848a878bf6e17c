"""G-buffers: what the geometry passes leave per sample for the composite pass, kept per
(mesh, render parameters) so that a change of the shade table alone redraws no geometry.

The layout is in ``renderer/shaders/gbuffer.glsl``: ``surface`` RGBA32F (surface x light or
line colour; alpha: what covers the sample, with u and the specular/rim bands packed in) and
``fwidth`` RG16F (fwidth(u), for soften and a target's mip level; the material index),
plus a depth buffer, all multisampled when MSAA is on. One RGBA32F
fetch a sample keeps the composite cheap on llvmpipe, and u in 32-bit float (to within 2.4e-7)
puts floor(u W) where a single-pass shader puts it (16-bit would move band edges by up to
1/2048 of u). 512² x 4 samples is 24 MiB (16 + 4 + 4 bytes a sample).

``GBufferCache`` is an LRU bounded by entries and bytes (the newest always stays, however
large). An entry that falls out is recycled for the next miss of the same size and sample
count, so orbiting the camera (a miss every frame) does not reallocate.

Render targets are allocated through ``allocate``: sizes are checked against the driver's
limits first, the error flag after every object, and whatever was created is released when a
later part fails, so a target the driver can't hold is a ``GpuAllocationError`` (413) that
leaves nothing behind, and the next job renders.
"""

import logging
from collections import OrderedDict
from collections.abc import Callable

import moderngl

from renderer.gl.errors import GpuAllocationError
from renderer.render.cost import GBUFFER_BYTES_PER_SAMPLE

log = logging.getLogger("shade_table.gl")

DEFAULT_GBUFFER_BYTES = 192 * 1024 * 1024
DEFAULT_GBUFFER_ENTRIES = 3
# surface RGBA32F + fwidth/material RG16F + depth: declared once, with the cost model
BYTES_PER_SAMPLE = GBUFFER_BYTES_PER_SAMPLE
AUX_BYTES_PER_SAMPLE = 8  # the aux RG32F a style may ask for (renderer/render/styles.py aux)
MiB = 1024 * 1024


def max_target_side(ctx: moderngl.Context) -> int:
    """The largest render-target side the driver takes (textures and renderbuffers)."""
    info = ctx.info
    sides = [int(info.get(k, 0)) for k in ("GL_MAX_TEXTURE_SIZE", "GL_MAX_RENDERBUFFER_SIZE")]
    return min((s for s in sides if s > 0), default=0)


def max_samples(ctx: moderngl.Context) -> int:
    """The most MSAA samples both the float colour textures and the depth renderbuffer take."""
    info = ctx.info
    counts = [int(info.get(k, 0)) for k in ("GL_MAX_SAMPLES", "GL_MAX_COLOR_TEXTURE_SAMPLES")]
    return max(min((c for c in counts if c > 0), default=1), 1)


def nbytes(size: tuple[int, int], samples: int, aux: bool = False) -> int:
    per_sample = BYTES_PER_SAMPLE + (AUX_BYTES_PER_SAMPLE if aux else 0)
    return size[0] * size[1] * max(samples, 1) * per_sample


def describe(size: tuple[int, int], samples: int, nbytes: int) -> str:
    return f"{size[0]}×{size[1]}×{max(samples, 1)} render target ({nbytes / MiB:.0f} MiB)"


def allocate(
    ctx: moderngl.Context,
    what: str,
    steps: list[Callable[[list], object]],
    max_side: int = 0,
    size: tuple[int, int] | None = None,
) -> list:
    """Create ``steps`` in order (each is given the objects made before it) -> the objects.

    ``what`` names the thing in messages ("a 8192×8192×4 render target (5632 MiB)"). Drivers
    report a refused allocation through the error flag, not an exception (llvmpipe leaves the
    texture empty and the framebuffer incomplete), so the flag is read after each step and the
    first refusal stops the rest from being allocated at all. On any failure every object
    created so far is released."""
    if size is not None and max_side and max(size) > max_side:
        raise GpuAllocationError(
            f"{what} is over this GPU's largest render target of {max_side} pixels a side: "
            "ask for a smaller size or supersample",
            "size",
        )
    # The flag is sticky: read (and so clear) it first, so that an earlier call's error on this
    # context is not taken for this allocation's refusal.
    stale = ctx.error
    if stale != "GL_NO_ERROR":
        log.warning("a GL error was pending before an allocation: %s", stale)
    made: list = []
    try:
        for step in steps:
            made.append(step(made))
            if ctx.error != "GL_NO_ERROR":
                raise GpuAllocationError(
                    f"the GPU could not allocate {what}: ask for a "
                    "smaller size, supersample or msaa",
                    "size",
                )
    except moderngl.Error as e:  # an incomplete framebuffer: a part could not be stored
        release_all(made)
        raise GpuAllocationError(
            f"the GPU could not allocate {what}: ask for a smaller size, supersample or msaa",
            "size",
        ) from e
    except BaseException:
        release_all(made)
        raise
    return made


def release_all(objects) -> None:
    for o in reversed(list(objects)):
        if o is not None:  # a part this target goes without
            o.release()


class GBuffer:
    """The per-sample inputs of one frame. ``samples`` is 1 without MSAA (plain textures).
    ``drawn`` is the renderer's number for the geometry pass that filled it (0: none yet), so
    what was derived from its contents (the output's uniform-pixel map) can name them."""

    surface: moderngl.Texture
    fwidth: moderngl.Texture
    depth: moderngl.Renderbuffer
    aux: moderngl.Texture | None
    fbo: moderngl.Framebuffer

    def __init__(
        self,
        ctx: moderngl.Context,
        size: tuple[int, int],
        samples: int,
        max_side: int = 0,
        aux: bool = False,
    ):
        self.size = size
        self.samples = samples
        self.has_aux = aux
        self.drawn = 0
        ms = samples if samples > 1 else 0
        self.nbytes = nbytes(size, samples, aux)
        # The surface first: it is the largest, so a refusal comes before the rest is made.
        self.surface, self.fwidth, self.depth, self.aux, self.fbo = allocate(
            ctx,
            "a " + describe(size, samples, self.nbytes),
            [
                lambda _: ctx.texture(size, 4, dtype="f4", samples=ms),
                lambda _: ctx.texture(size, 2, dtype="f2", samples=ms),
                lambda _: ctx.depth_renderbuffer(size, samples=ms),
                lambda _: ctx.texture(size, 2, dtype="f4", samples=ms) if aux else None,
                lambda made: ctx.framebuffer([t for t in made[:2] + made[3:] if t], made[2]),
            ],
            max_side,
            size,
        )
        if not ms:
            for t in (self.surface, self.fwidth, self.aux):
                if t is not None:
                    t.filter = (moderngl.NEAREST, moderngl.NEAREST)

    @property
    def shape(self) -> tuple:
        return self.size, self.samples, self.has_aux

    def release(self) -> None:
        for o in (
            self.fbo,
            self.surface,
            self.fwidth,
            self.depth,
            self.aux,
        ):
            if o is not None:
                o.release()


class GBufferCache:
    """``get(key, size, samples) -> (GBuffer, hit)``. On a miss the buffer's contents are
    stale and the caller must redraw it; ``invalidate`` drops an entry whose draw failed."""

    def __init__(
        self,
        ctx: moderngl.Context,
        max_bytes: int = DEFAULT_GBUFFER_BYTES,
        max_entries: int = DEFAULT_GBUFFER_ENTRIES,
        before_release: Callable[[], None] | None = None,
    ):
        self.ctx = ctx
        self.max_bytes = int(max_bytes)
        self.max_entries = max(int(max_entries), 1)
        self._before_release = before_release
        self._entries: OrderedDict[tuple, GBuffer] = OrderedDict()
        self.max_side = max_target_side(ctx)  # a test may lower it to reach the refusal
        self.hits = 0
        self.misses = 0
        self.allocations = 0

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key) -> bool:
        return key in self._entries

    @property
    def nbytes(self) -> int:
        return sum(g.nbytes for g in self._entries.values())

    def get(
        self, key: tuple, size: tuple[int, int], samples: int, aux: bool = False
    ) -> tuple[GBuffer, bool]:
        shape = (size, samples, aux)
        g = self._entries.get(key)
        if g is not None and g.shape == shape:
            self._entries.move_to_end(key)
            self.hits += 1
            return g, True
        self.misses += 1
        if g is not None:  # same key, other shape: cannot happen with the params in the key
            self._release(self._entries.pop(key))
        need = nbytes(size, samples, aux)
        spare = None
        while self._entries and (
            len(self._entries) >= self.max_entries or self.nbytes + need > self.max_bytes
        ):
            _, old = self._entries.popitem(last=False)
            if spare is None and old.shape == shape:
                spare = old
            else:
                self._release(old)
        if spare is None:
            try:
                spare = GBuffer(self.ctx, size, samples, self.max_side, aux)
            except GpuAllocationError:
                if not self._entries:
                    raise
                # What the kept G-buffers hold may be the memory that is missing.
                self.clear()
                spare = GBuffer(self.ctx, size, samples, self.max_side, aux)
            self.allocations += 1
        self._entries[key] = spare
        return spare, False

    def invalidate(self, key: tuple) -> None:
        g = self._entries.pop(key, None)
        if g is not None:
            self._release(g)

    def _release(self, g: GBuffer) -> None:
        if self._before_release is not None:
            self._before_release()
        g.release()

    def release_above(self, max_bytes: int) -> int:
        """Drop the buffers bigger than ``max_bytes`` -> the bytes freed."""
        big = [k for k, g in self._entries.items() if g.nbytes > max_bytes]
        freed = 0
        for k in big:
            g = self._entries.pop(k)
            freed += g.nbytes
            self._release(g)
        return freed

    def clear(self) -> None:
        for g in self._entries.values():
            self._release(g)
        self._entries.clear()
