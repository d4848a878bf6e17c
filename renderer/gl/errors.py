"""What the GL layer can fail with, importable without moderngl: the server process unpickles
these from the render child and maps them to HTTP without ever loading GL."""

from renderer.errors import BusyError, LimitError


class QueueFullError(BusyError):
    """The render queue is full: try again shortly (HTTP 503 + Retry-After)."""

    code = "queue_full"


class RenderTimeoutError(BusyError):
    """The render did not start (or finish) within its time limit; the child drawing it was
    stopped, so the next job gets a working renderer."""

    code = "render_timeout"


class RendererCrashedError(BusyError):
    """The render process died under a job (a driver crash, the kernel's OOM killer) or its
    context stopped working; a fresh one is started for the next job."""

    code = "renderer_restarted"


class WorkerClosedError(RuntimeError):
    pass


class GpuAllocationError(LimitError):
    """The driver refused memory for a render target, texture or buffer (GL_OUT_OF_MEMORY or
    an incomplete framebuffer after one): the request is too large for this GPU."""

    code = "gpu_out_of_memory"


class RenderFailedError(RuntimeError):
    """An unexpected error in the render process (a bug), carried as text: the original
    exception may not unpickle without GL."""
