"""server/cli.py's export and convert: the formats and options of ``export --help`` come from
the registry, and -O values are checked by the same specs as the API's query strings."""

import pytest

from renderer import formats
from server.cli import build_parser, main


def export_help() -> str:
    subparsers = build_parser()._subparsers._group_actions[0]  # type: ignore[union-attr]
    return subparsers.choices["export"].format_help()


def test_export_help_lists_every_format_and_option():
    text = export_help()
    for name, fmt in formats.FORMATS.items():
        assert f"\n  {name:<8} " in text, name
        for spec in fmt.options.values():
            assert f" {spec.name}=" in text, (name, spec.name)
    assert "size=16..1024 (default 256)" in text and "cross_from=1..9|none" in text
    assert "target=godot|unity|three|blender|gl (required)" in text


@pytest.mark.parametrize(
    "args,named",
    [
        (["-f", "png", "-O", "foo=1"], "foo: format png takes no option 'foo'"),
        (["-f", "png", "-O", "height=²"], "height: must be a whole number"),
        (["-f", "css", "-O", "selector=</style><script>"], "selector: must be a CSS selector"),
        (["-f", "bundle"], "target: format bundle needs target"),
        (["-f", "tam", "-w", "1"], "width: must be between 2 and 4096"),
    ],
)
def test_options_are_checked_by_the_specs(tmp_path, capsys, args, named):
    assert main(["export", "lander-two-tone", "-o", str(tmp_path / "x"), *args]) == 2
    assert named in capsys.readouterr().err


def test_options_reach_the_file(tmp_path):
    out = tmp_path / "toon.16.png"
    assert main(["export", "lander-two-tone", "-f", "png16", "-O", "height=3", "-o", str(out)]) == 0
    assert out.read_bytes()[16:24] == (32).to_bytes(4, "big") + (3).to_bytes(4, "big")
    shd = tmp_path / "toon.shd"
    assert main(["export", "lander-two-tone", "-f", "shd", "-o", str(shd)]) == 0
    assert main(["convert", str(shd), str(tmp_path / "t.bin"), "-O", "channels=3", "-w", "8"]) == 0
    assert (tmp_path / "t.bin").stat().st_size == 8 * 3 * 4
