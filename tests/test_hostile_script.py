"""The hostile-input script (tools/hostile.py) passes: every attack gets the answer it should,
in time, within its memory budget, and the next render works."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.gl
@pytest.mark.slow
def test_every_attack_is_answered_well(tmp_path):
    table = tmp_path / "hostile.md"
    result = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "hostile.py"), "--markdown", str(table)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    rows = [line for line in table.read_text().splitlines() if line.startswith("| ")]
    assert len(rows) > 25  # the header and one row an attack: none was skipped
