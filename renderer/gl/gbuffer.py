"""G-buffers: what the geometry passes leave per sample for the composite pass, kept per
(mesh, render parameters) so that a change of the shade table alone redraws no geometry.

The layout is in ``renderer/shaders/gbuffer.glsl``: ``surface`` RGBA32F (surface x light or
line colour; alpha: what covers the sample, with u and the specular/rim bands packed in) and
``fwidth`` R16F (for soften), plus a depth buffer, all multisampled when MSAA is on. One RGBA32F
fetch a sample keeps the composite cheap on llvmpipe, and u in 32-bit float (to within 2.4e-7)
puts floor(u W) where a single-pass shader puts it (16-bit would move band edges by up to
1/2048 of u). 512² x 4 samples is 22 MiB (16 + 2 + 4 bytes a sample).

``GBufferCache`` is an LRU bounded by entries and bytes (the newest always stays, however
large). An entry that falls out is recycled for the next miss of the same size and sample
count, so orbiting the camera (a miss every frame) does not reallocate.
"""

from collections import OrderedDict
from collections.abc import Callable

import moderngl

DEFAULT_GBUFFER_BYTES = 192 * 1024 * 1024
DEFAULT_GBUFFER_ENTRIES = 3
BYTES_PER_SAMPLE = 16 + 2 + 4  # surface RGBA32F + fwidth R16F + depth


class GBuffer:
    """The per-sample inputs of one frame. ``samples`` is 1 without MSAA (plain textures)."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int], samples: int):
        self.size = size
        self.samples = samples
        ms = samples if samples > 1 else 0
        self.surface = ctx.texture(size, 4, dtype="f4", samples=ms)
        self.fwidth = ctx.texture(size, 1, dtype="f2", samples=ms)
        if not ms:
            for t in (self.surface, self.fwidth):
                t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.depth = ctx.depth_renderbuffer(size, samples=ms)
        self.fbo = ctx.framebuffer([self.surface, self.fwidth], self.depth)
        self.nbytes = size[0] * size[1] * max(samples, 1) * BYTES_PER_SAMPLE

    @property
    def shape(self) -> tuple:
        return self.size, self.samples

    def release(self) -> None:
        for o in (self.fbo, self.surface, self.fwidth, self.depth):
            o.release()


class GBufferCache:
    """``get(key, size, samples) -> (GBuffer, hit)``. On a miss the buffer's contents are
    stale and the caller must redraw it; ``invalidate`` drops an entry whose draw failed."""

    def __init__(self, ctx: moderngl.Context, max_bytes: int = DEFAULT_GBUFFER_BYTES,
                 max_entries: int = DEFAULT_GBUFFER_ENTRIES,
                 before_release: Callable[[], None] | None = None):
        self.ctx = ctx
        self.max_bytes = int(max_bytes)
        self.max_entries = max(int(max_entries), 1)
        self._before_release = before_release
        self._entries: OrderedDict[tuple, GBuffer] = OrderedDict()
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

    def get(self, key: tuple, size: tuple[int, int], samples: int) -> tuple[GBuffer, bool]:
        g = self._entries.get(key)
        if g is not None and g.shape == (size, samples):
            self._entries.move_to_end(key)
            self.hits += 1
            return g, True
        self.misses += 1
        if g is not None:  # same key, other shape: cannot happen with the params in the key
            self._release(self._entries.pop(key))
        need = size[0] * size[1] * max(samples, 1) * BYTES_PER_SAMPLE
        spare = None
        while self._entries and (len(self._entries) >= self.max_entries
                                 or self.nbytes + need > self.max_bytes):
            _, old = self._entries.popitem(last=False)
            if spare is None and old.shape == (size, samples):
                spare = old
            else:
                self._release(old)
        if spare is None:
            spare = GBuffer(self.ctx, size, samples)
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

    def clear(self) -> None:
        for g in self._entries.values():
            self._release(g)
        self._entries.clear()
