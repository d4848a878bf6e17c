"""Helpers for the processes the server starts beside itself (the render process, the draft
maker): no GL, no HTTP."""

import contextlib
import os
import signal
import sys


def die_with_parent(parent_pid: int) -> None:
    """Linux: be killed with the server (even by SIGKILL), not left working for nobody."""
    if sys.platform != "linux":
        return
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent_pid:  # the parent died before the prctl took effect
        os._exit(0)


def background_worker(parent_pid: int) -> None:
    """A process pool's initializer for work that must yield to renders: a lower CPU
    priority, and gone with the server."""
    die_with_parent(parent_pid)
    with contextlib.suppress(OSError):
        os.nice(10)
