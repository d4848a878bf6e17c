"""The limits table in docs/DESIGN.md names every limit the server applies."""

from pathlib import Path

from server.settings import Settings

DESIGN = Path(__file__).resolve().parents[1] / "docs" / "DESIGN.md"


def test_every_limit_setting_is_documented():
    section = DESIGN.read_text().split("## 8. Limits", 1)[1]
    missing = [
        name
        for name in Settings(renderer=False).limits()
        if f"`{name.upper()}`" not in section and f"{name.upper()}`" not in section
    ]
    assert missing == []
