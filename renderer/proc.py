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


def give_back_heap() -> None:
    """glibc: return the free memory at the top and in the holes of the heap to the system
    (``malloc_trim(0)``). Freed blocks below the mmap threshold (128 KiB at first, raised as
    big blocks are freed) stay in the process otherwise, so its RSS only ever rises after a big
    job; called after one, not per request (a trim walks the whole heap: ~1 ms a 100 MB)."""
    if sys.platform != "linux":
        return
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6").malloc_trim(0)


def rss_bytes(pid: int) -> int | None:
    """A process's resident size from /proc (Linux), None where it can't be read."""
    try:
        with open(f"/proc/{pid}/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None
