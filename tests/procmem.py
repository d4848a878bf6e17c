"""Processes from /proc (Linux): a server's children, and the memory of a process tree (what the
hostile-input tests measure a server by)."""

import contextlib
from pathlib import Path


def vm_kib(pid: int | str, field: str = "VmHWM") -> int:
    """VmRSS or VmHWM (the peak since start or the last ``reset_peak``) in KiB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise LookupError(f"{field} of process {pid}")


def reset_peak(pid: int | str) -> None:
    Path(f"/proc/{pid}/clear_refs").write_text("5")  # Linux: VmHWM := VmRSS


def children(pid: int, cmdline_has: bytes = b"") -> list[int]:
    """The processes whose parent is ``pid`` (and whose command line holds ``cmdline_has``)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (stat.parent / "cmdline").read_bytes() if cmdline_has else b""
        except (OSError, ValueError, IndexError):
            continue
        if ppid == pid and cmdline_has in cmdline:
            found.append(int(stat.parent.name))
    return found


def running(pid: int) -> bool:
    """Exists and is not a zombie waiting to be reaped."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def tree(pid: int) -> list[int]:
    """``pid`` and its descendants (the server and its GL render process)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        for task in Path(f"/proc/{p}/task").glob("*"):
            with contextlib.suppress(OSError):
                todo += [int(c) for c in (task / "children").read_text().split()]
    return out


class PeakGrowth:
    """``with PeakGrowth(pid) as g: ...``; then ``g.kib``: how far above its resident size at
    the start each process of the tree peaked, the largest of them."""

    def __init__(self, pid: int):
        self.pids = [p for p in tree(pid) if _alive(p)]
        self.kib = 0

    def __enter__(self) -> "PeakGrowth":
        for p in self.pids:
            reset_peak(p)
        self.start = {p: vm_kib(p, "VmRSS") for p in self.pids}
        return self

    def __exit__(self, *exc) -> None:
        self.kib = max(
            (vm_kib(p, "VmHWM") - self.start[p] for p in self.pids if _alive(p)), default=0
        )


def _alive(pid: int) -> bool:
    """Not gone, and not a zombie (whose status has no memory lines): a render process may be
    replaced while it is measured."""
    try:
        return "VmHWM:" in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
