"""The one place that creates an OpenGL context (headless EGL through ModernGL)."""

import moderngl

# GL 3.3 core is all the pipeline needs (geometry shaders, texelFetch, multisampled
# renderbuffers); llvmpipe offers 4.5.
REQUIRED_VERSION = 330


def create_context() -> moderngl.Context:
    """A standalone EGL context: Mesa llvmpipe without a GPU, the vendor's EGL with one.

    Raises ``RuntimeError`` (with the driver's message) when EGL is unavailable."""
    try:
        # moderngl's stub types each **settings value as a dict; backend is a string.
        ctx = moderngl.create_context(standalone=True, backend="egl", require=REQUIRED_VERSION)  # type: ignore[arg-type]
    except Exception as e:  # glcontext raises bare Exceptions with the EGL error text
        raise RuntimeError(f"cannot create a headless EGL OpenGL context: {e}") from e
    return ctx


def renderer_info(ctx: moderngl.Context) -> dict:
    """What /api/health and the benchmarks report about the GL implementation."""
    info = ctx.info
    lw = info.get("GL_ALIASED_LINE_WIDTH_RANGE", (1.0, 1.0))
    return {
        "renderer": info.get("GL_RENDERER", ""),
        "version": info.get("GL_VERSION", ""),
        "vendor": info.get("GL_VENDOR", ""),
        "glsl": info.get("GL_SHADING_LANGUAGE_VERSION", ""),
        "max_samples": int(info.get("GL_MAX_SAMPLES", 1)),
        "max_texture_size": int(info.get("GL_MAX_TEXTURE_SIZE", 0)),
        "max_renderbuffer_size": int(info.get("GL_MAX_RENDERBUFFER_SIZE", 0)),
        "line_width_range": [float(lw[0]), float(lw[1])],
    }
