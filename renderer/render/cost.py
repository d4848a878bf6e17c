"""What a render request will cost, known before any work starts, and the budget it must fit.

A render's memory is its G-buffer (per sample: RGBA32F surface, RG16F fwidth and material,
24-bit depth in a 32-bit word: ``GBUFFER_BYTES_PER_SAMPLE``, what ``renderer/gl/gbuffer.py``
allocates) and its output images; its time grows with the samples it shades and the frames it
draws. Both are products of numbers in the request (size × MSAA × supersample² × frames), so
a request over budget is refused with a ``LimitError`` naming the limit, instead of failing
gigabytes later.

Beside those, what the render process makes for the request's look: its style's texture (a
matcap's sphere map, a tonal art map, a decoded image: each style's ``texture_bytes`` in
renderer/render/styles.py) and an engine preview's frames and drift figure (``preview_bytes``
in renderer/render/engines.py), checked together against ``max_work_bytes`` and refused naming
the field that asked for them (``style.size``, ``style.image``, ``target``).
"""

from __future__ import annotations

from dataclasses import dataclass

from renderer.errors import LimitError
from renderer.limits import limit, setting_of
from renderer.render import engines, styles
from renderer.render.params import MAX_SIZE, MAX_SUPERSAMPLED_SIDE, RenderParams

#: G-buffer bytes per sample: RGBA32F surface (16) + RG16F fwidth/material (4) + depth (4: the
#: depth renderbuffer is GL_DEPTH_COMPONENT24, no stencil, which drivers keep in 32 bits)
GBUFFER_BYTES_PER_SAMPLE = 16 + 4 + 4


@dataclass(frozen=True)
class RenderLimits:
    """Per-request budgets; the server reads them from its settings (``SHADE_TABLE_MAX_...``,
    made from these declarations: ``renderer/limits.py``).

    The defaults let a 4096² image at MSAA 1 (or 2048² at MSAA 4: a 384 MiB G-buffer) and a
    120-frame 512² turntable through, each under 1 GB of the render process's memory, and keep
    several such requests at once inside a 24 GB machine."""

    max_side: int = limit(
        MAX_SIZE,
        f"an output image side (size × supersample stays within {MAX_SUPERSAMPLED_SIDE})",
        unit="pixels",
        setting="max_image",
        ge=16,
        le=MAX_SIZE,  # the render schema's own bound on a side
    )
    #: A frame's peak in the render process is its G-buffer and its output targets. Measured
    #: (llvmpipe, the torus, peak RSS over the process before): 4096² at MSAA 4 +2,049 MiB,
    #: over the 1 GB one render may grow the process by; 4096² at MSAA 1 +903 MiB; 2048² at
    #: MSAA 4 +512 MiB.
    max_frame_samples: int = limit(
        MAX_SIZE * MAX_SIZE,
        "one frame's G-buffer samples (width × height × MSAA × supersample², "
        f"{GBUFFER_BYTES_PER_SAMPLE} bytes each); the default is a {MAX_SIZE}² frame at MSAA 1 "
        f"or a {MAX_SIZE // 2}² one at MSAA 4, so one render grows the render process by less "
        "than 1 GB",
        unit="samples",
    )
    max_request_pixels: int = limit(
        64 * 1024 * 1024,
        "the output pixels of a whole request: every sheet cell or turntable frame",
        unit="pixels",
    )
    max_request_samples: int = limit(
        256 * 1024 * 1024,
        "the samples a whole request shades (frames × samples a frame): its time budget",
        unit="samples",
    )
    max_work_bytes: int = limit(
        1024 * 1024 * 1024,
        "the render process's memory for a request's style texture (a matcap, a tonal art "
        "map, a decoded image) and engine preview together",
        unit="bytes",
        ge=0,
    )


@dataclass(frozen=True)
class Cost:
    frames: int
    pixels: int  # output pixels of one frame
    samples: int  # G-buffer samples of one frame
    style_bytes: int = 0  # the style's texture, made once for every frame
    target_bytes: int = 0  # an engine preview of one frame (frames are drawn one at a time)

    @property
    def gbuffer_bytes(self) -> int:
        return self.samples * GBUFFER_BYTES_PER_SAMPLE


def cost(params: RenderParams, frames: int = 1) -> Cost:
    w, h = params.size
    ss = params.supersample
    dw, dh = params.drawn_size
    preview = 0 if params.target is None else engines.preview_bytes(dw * dh)
    return Cost(
        frames, w * h, w * h * ss * ss * params.msaa, styles.texture_bytes(params.style), preview
    )


def check(
    params: RenderParams, limits: RenderLimits, frames: int = 1, what: str = "render"
) -> Cost:
    """``cost(params, frames)``, or a LimitError naming the first limit it breaks."""
    c = cost(params, frames)
    w, h = params.size
    if max(w, h) > limits.max_side:
        raise LimitError(
            f"{max(w, h)} pixels a side is over this server's limit of "
            f"{limits.max_side} ({setting_of(RenderLimits, 'max_side')})",
            "size",
        )
    if c.samples > limits.max_frame_samples:
        raise LimitError(
            f"{w}×{h} × {params.msaa} MSAA samples × {params.supersample}² supersampling is "
            f"{c.samples:,} samples a frame ({c.gbuffer_bytes / 2**30:.1f} GiB of G-buffer), "
            f"over the limit of {limits.max_frame_samples:,} (max_frame_samples); lower the "
            "size, antialias.msaa or antialias.supersample",
            "antialias",
        )
    if frames * c.pixels > limits.max_request_pixels:
        raise LimitError(
            f"this {what} makes {frames} × {w}×{h} = {frames * c.pixels:,} output "
            f"pixels, over the limit of {limits.max_request_pixels:,} "
            "(max_request_pixels)",
            "size",
        )
    if frames * c.samples > limits.max_request_samples:
        raise LimitError(
            f"this {what} shades {frames} × {c.samples:,} = "
            f"{frames * c.samples:,} samples, over the limit of "
            f"{limits.max_request_samples:,} (max_request_samples)",
            "antialias",
        )
    _check_work(params, c, limits)
    return c


def _gib(n: int) -> str:
    return f"{n / 2**30:.2f} GiB"


def _check_work(params: RenderParams, c: Cost, limits: RenderLimits) -> None:
    budget = limits.max_work_bytes
    kind = params.style.kind
    if c.style_bytes > budget:
        field = styles.SPECS[kind].cost_field
        raise LimitError(
            f"the {kind} style's texture takes {_gib(c.style_bytes)} of the render process's "
            f"memory, over the limit of {_gib(budget)} (max_work_bytes); lower {field}",
            field,
        )
    if c.style_bytes + c.target_bytes > budget:
        assert params.target is not None  # only a preview adds target_bytes
        title = engines.ENGINES[params.target.engine].title
        w, h = params.drawn_size
        with_style = f" with the {kind} style's {_gib(c.style_bytes)}" if c.style_bytes else ""
        raise LimitError(
            f"previewing a {w}×{h} render as {title} shows it takes "
            f"{_gib(c.target_bytes)} of the render process's memory{with_style}, over the "
            f"limit of {_gib(budget)} (max_work_bytes); lower the size or drop target",
            "target",
        )
