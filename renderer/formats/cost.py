"""What an export will cost, known from the request alone, and the budget it must fit.

Each format's ``cost(values, width, ramps)`` (``values``: its resolved options) gives the
export's peak memory in the writer (``bytes``: the output and every array it holds at once)
and its ``work`` in array operations on texels (one texel of one array written once, about
3 ns on the machine the defaults were measured on), both upper bounds,
and the option that drives them (``field``, for the refusal). ``check`` refuses an export over
``ExportLimits`` with a ``LimitError`` naming the setting, before any work starts; the server
reads the limits from its settings (``SHADE_TABLE_MAX_EXPORT_...``).
"""

from dataclasses import dataclass

from renderer.errors import LimitError
from renderer.limits import limit

MiB = 1024 * 1024
#: what every writer holds whatever the options: the ramp, its table, a zip's directory
BASE_BYTES = MiB


@dataclass(frozen=True)
class ExportLimits:
    """Per-export budgets. The defaults let every format through at its largest image (a
    4096² matcap, png16 or atlas: 64-128 MiB of pixels) and refuse what took tens of seconds
    (a 1024² tonal art map at spacing 1: ~6.9e10 operations, 26-54 s of CPU)."""

    max_export_bytes: int = limit(
        384 * MiB,
        "peak memory of one export's writer, estimated from its options before it starts",
        unit="bytes",
    )
    max_export_work: int = limit(
        2_500_000_000,
        "array operations on texels of one export, estimated from its options (about 3 ns "
        "each on the machine the defaults were measured on: 2.5e9 is some 8 s): its time budget",
        unit="operations",
    )
    export_timeout_s: float = limit(
        30.0,
        "one export, waiting for a free export process included; past it the process writing "
        "it is stopped and the request gets 503",
        unit="s",
    )


@dataclass(frozen=True)
class Cost:
    bytes: int
    work: int
    field: str = "width"  # the option that drives the cost most


def text_cost(bytes_per_texel: int, work_per_texel: int = 4):
    """The cost of a format whose file grows with the table only (code, text, small zips)."""

    def cost(values: dict, width: int, ramps: int = 1) -> Cost:
        """A file that grows with the table's width only: a few bytes and operations a
        texel."""
        return Cost(
            BASE_BYTES + 4 * bytes_per_texel * width * ramps, work_per_texel * width * ramps
        )

    return cost


def check(fmt: str, cost: Cost, limits: ExportLimits) -> None:
    """``LimitError`` naming the setting (and, as its field, the option to lower) when the
    export is over a budget."""
    if cost.bytes > limits.max_export_bytes:
        raise LimitError(
            f"this {fmt} export needs about {cost.bytes / MiB:,.0f} MiB, over this server's "
            f"limit of {limits.max_export_bytes / MiB:,.0f} MiB (max_export_bytes); lower "
            f"{cost.field}",
            cost.field,
        )
    if cost.work > limits.max_export_work:
        raise LimitError(
            f"this {fmt} export is about {cost.work:.2g} operations on texels, over this server's "
            f"limit of {limits.max_export_work:.2g} (max_export_work); lower {cost.field}",
            cost.field,
        )
