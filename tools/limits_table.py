"""The limits tables of README.md and docs/DESIGN.md, made from the registry.

    .venv/bin/python tools/limits_table.py           # print the table
    .venv/bin/python tools/limits_table.py --write   # rewrite it in both documents
    .venv/bin/python tools/limits_table.py --check   # exit 1 when a document differs

The table stands between ``BEGIN`` and ``END`` (HTML comments, so they don't show) in each of
``DOCS``; the rest of a document is left alone. ``tests/test_limits.py`` checks that the
documents hold what this prints, so a limit's default or wording changes in its declaration
(``server.settings.LIMITS``) and here, never in the docs by hand.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from renderer.limits import Limit  # noqa: E402
from server.settings import LIMITS  # noqa: E402

DOCS = (ROOT / "README.md", ROOT / "docs" / "DESIGN.md")
BEGIN = "<!-- limits table: made by tools/limits_table.py --write; do not edit by hand -->"
END = "<!-- end of limits table -->"
KiB, MiB, GiB = 1 << 10, 1 << 20, 1 << 30


def shown(spec: Limit) -> str:
    """A default as people read it: 64 MiB, 60 s, 5 M triangles, 8192² pixels."""
    value = spec.default
    if spec.unit == "s":
        return f"{value:g} s"
    if spec.unit == "bytes":
        for size, name in ((GiB, "GiB"), (MiB, "MiB"), (KiB, "KiB")):
            if value >= size and value % size == 0:
                return f"{value // size:g} {name}"
        return f"{value:,} bytes"
    assert isinstance(value, int), f"{spec.setting}: a count must be a whole number"
    side = round(value**0.5)
    if spec.unit == "pixels" and value > 4096 and side * side == value:
        number = f"{side}²"
    elif value >= 1_000_000 and value % 1_000_000 == 0:
        number = f"{value // 1_000_000} M"
    elif value >= MiB and value % MiB == 0:
        number = f"{value // MiB} Mi"
    else:
        number = f"{value:,}" if value >= 10_000 else str(value)
    return f"{number} {spec.unit}"


def table(limits: tuple[Limit, ...] = LIMITS) -> str:
    rows = ["| setting | default | what it bounds | read by |", "|---|---|---|---|"]
    for spec in limits:
        rows.append(
            f"| `{spec.setting.upper()}` | {shown(spec)} | {spec.description} | {spec.reader} |"
        )
    return "\n".join(rows)


def block() -> str:
    return f"{BEGIN}\n{table()}\n{END}"


def current(text: str, path: Path) -> str:
    """The table block a document holds now."""
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise SystemExit(f"{path}: no limits table between {BEGIN!r} and {END!r}")
    return text[start : end + len(END)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="rewrite the tables in the docs")
    mode.add_argument("--check", action="store_true", help="exit 1 when a doc's table differs")
    args = parser.parse_args(argv)
    if not (args.write or args.check):
        print(table())
        return 0
    stale = []
    for path in DOCS:
        text = path.read_text()
        if current(text, path) != block():
            stale.append(path)
            if args.write:
                path.write_text(text.replace(current(text, path), block()))
    for path in stale:
        print(f"{path.relative_to(ROOT)}: {'rewritten' if args.write else 'out of date'}")
    return 1 if stale and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
