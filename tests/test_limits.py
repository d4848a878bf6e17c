"""The limits registry: one declaration per limit, read by the settings, /api/health and the
docs; and the docs' figures (every limit's default, G-buffer bytes a sample) equal the code's."""

import dataclasses
import importlib.util
import re
from pathlib import Path

import pytest
from pydantic import ValidationError

from renderer.gl.gbuffer import AUX_BYTES_PER_SAMPLE, GBuffer
from renderer.limits import Limit, declared, limit
from renderer.mesh import MeshLimits
from renderer.render.cost import GBUFFER_BYTES_PER_SAMPLE, RenderLimits
from server.settings import LIMITS, ServiceLimits, Settings

ROOT = Path(__file__).resolve().parents[1]
MiB = 1024 * 1024


def _tool():
    spec = importlib.util.spec_from_file_location("limits_table", ROOT / "tools/limits_table.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# --- the registry ------------------------------------------------------------------------------


def test_each_limit_is_declared_once_and_settings_has_exactly_those():
    names = [spec.setting for spec in LIMITS]
    assert len(names) == len(set(names))
    fields = Settings.model_fields
    for spec in LIMITS:
        f = fields[spec.setting]
        assert (f.default, f.description) == (spec.default, spec.description), spec.setting
    # A limit added to Settings by hand (max_* or *_timeout_s) instead of declared: the docs
    # and /api/health would miss it. Declare it with renderer.limits.limit() instead
    # (docs/ARCHITECTURE.md, "How to add a limit").
    by_hand = [
        name
        for name in fields
        if (name.startswith("max_") or name.endswith("_timeout_s")) and name not in names
    ]
    assert by_hand == []


def test_the_renderer_dataclasses_hold_the_defaults():
    settings = Settings(renderer=False)
    assert settings.mesh_limits() == MeshLimits()
    assert settings.render_limits() == RenderLimits()
    assert settings.limits_for(ServiceLimits) == ServiceLimits()
    assert settings.limits() == {spec.setting: spec.default for spec in LIMITS}
    # the settings' name where it differs from the field's, and the renderer's own bound
    assert Settings.model_fields["max_image"].default == RenderLimits().max_side == 4096
    assert Settings.model_fields["upload_timeout_s"].default == MeshLimits().max_load_seconds


def test_every_limit_is_read_from_its_environment_variable(monkeypatch):
    for spec in LIMITS:
        value = spec.default - 1 if spec.le is not None else spec.default * 2
        monkeypatch.setenv(spec.env, str(value))
    settings = Settings(renderer=False)
    expected = {s.setting: (s.default - 1 if s.le is not None else s.default * 2) for s in LIMITS}
    assert settings.limits() == expected
    assert settings.mesh_limits().max_bytes == 128 * MiB
    assert settings.mesh_limits().max_load_seconds == 120.0
    assert settings.render_limits().max_side == 4095


@pytest.mark.parametrize(
    "env, value, message",
    [
        ("SHADE_TABLE_MAX_IMAGE", "4097", "less than or equal to 4096"),
        ("SHADE_TABLE_MAX_IMAGE", "8", "greater than or equal to 16"),
        ("SHADE_TABLE_MAX_TRIANGLES", "0", "greater than or equal to 1"),
        ("SHADE_TABLE_RENDER_TIMEOUT_S", "0", "greater than 0"),
        ("SHADE_TABLE_MAX_BODY_BYTES", "100", "greater than or equal to 1024"),
    ],
)
def test_a_limit_out_of_its_bounds_is_refused_naming_it(monkeypatch, env, value, message):
    monkeypatch.setenv(env, value)
    with pytest.raises(ValidationError) as e:
        Settings(renderer=False)
    assert e.value.errors()[0]["loc"] == (env.removeprefix("SHADE_TABLE_").lower(),)
    assert message in str(e.value)


def test_a_limits_dataclass_field_without_a_declaration_is_refused():
    @dataclasses.dataclass(frozen=True)
    class Partly:
        declared_one: int = limit(3, "three things", unit="things")
        plain: int = 4

    with pytest.raises(TypeError, match=r"Partly\.plain is not declared with limit\(\)"):
        declared(Partly, "nobody")


def test_a_declaration_gives_a_setting_its_name_unit_and_bounds():
    @dataclasses.dataclass(frozen=True)
    class Export:
        max_export_bytes: int = limit(600 * MiB, "an export", unit="bytes")
        timeout: float = limit(30.0, "an export's time", unit="s", setting="export_timeout_s")

    size, timeout = declared(Export, "formats")
    assert size == Limit(
        "max_export_bytes", "max_export_bytes", Export, "formats", 600 * MiB, "an export",
        "bytes", ge=1,
    )  # fmt: skip
    assert (timeout.setting, timeout.attribute, timeout.gt, timeout.env) == (
        "export_timeout_s",
        "timeout",
        0,
        "SHADE_TABLE_EXPORT_TIMEOUT_S",
    )
    table = _tool().table((size, timeout))
    assert "| `MAX_EXPORT_BYTES` | 600 MiB | an export | formats |" in table
    assert "| `EXPORT_TIMEOUT_S` | 30 s | an export's time | formats |" in table


def test_health_lists_every_limit_with_this_servers_values(start_server):
    server = start_server(renderer=0, max_frames=7, render_timeout_s=12.5)
    with server.client() as c:
        limits = c.get("api/health").json()["limits"]
    # (LiveServer lowers max_upload_bytes for every test server)
    overrides = {"max_upload_bytes": server.settings["max_upload_bytes"], "max_frames": 7}
    assert limits == {**Settings(renderer=False).limits(), **overrides, "render_timeout_s": 12.5}


# --- the docs ----------------------------------------------------------------------------------


def test_the_docs_limit_tables_are_the_registrys():
    tool = _tool()
    for path in tool.DOCS:
        held = tool.current(path.read_text(), path)
        assert held == tool.block(), f"{path.name}: run tools/limits_table.py --write"
    table = tool.table()
    for row in (
        "| `MAX_UPLOAD_BYTES` | 64 MiB |",
        "| `MAX_TRIANGLES` | 1 M triangles |",
        "| `MAX_TEXTURE_PIXELS` | 8192² pixels |",
        "| `MAX_IMAGE` | 4096 pixels |",
        "| `MAX_FRAME_SAMPLES` | 16 Mi samples |",
        "| `RENDER_TIMEOUT_S` | 60 s |",
    ):
        assert row in table


def test_the_table_tool_checks_and_rewrites(tmp_path, monkeypatch, capsys):
    tool = _tool()
    doc = tmp_path / "doc.md"
    doc.write_text(f"before\n{tool.BEGIN}\n| stale |\n{tool.END}\nafter\n")
    monkeypatch.setattr(tool, "ROOT", tmp_path)
    monkeypatch.setattr(tool, "DOCS", (doc,))
    assert tool.main(["--check"]) == 1
    assert capsys.readouterr().out == "doc.md: out of date\n"
    assert tool.main(["--write"]) == 0
    assert doc.read_text() == f"before\n{tool.block()}\nafter\n"
    assert tool.main(["--check"]) == 0


DOCS = [ROOT / "README.md", ROOT / "docs" / "DESIGN.md", ROOT / "docs" / "RENDERING.md"]
HOSTILE = ROOT / "docs" / "HOSTILE.md"
CODE = [
    ROOT / "renderer/render/cost.py",
    ROOT / "renderer/gl/gbuffer.py",
    ROOT / "server/settings.py",
]
FORMAT_BYTES = {"RGBA32F": 16, "RG32F": 8, "RG16F": 4, "R16F": 2, "DEPTH_COMPONENT24": 4}


def _text(path: Path) -> str:
    return re.sub(r"\s+", " ", path.read_text())  # a figure may be wrapped over two lines


def test_every_bytes_a_sample_figure_is_the_codes():
    found = {}
    for path in DOCS + CODE:
        text = _text(path)
        if path.name == "README.md" or path.name == "DESIGN.md":
            text += " " + _tool().table()  # what the generated table says
        for m in re.finditer(r"(\d+) \+ (\d+) \+ (\d+) bytes a sample", text):
            assert sum(map(int, m.groups())) == GBUFFER_BYTES_PER_SAMPLE, path.name
            found[path.name] = found.get(path.name, 0) + 1
        pattern = r"(?<!\+ )\b(\d+) (more )?bytes (?:a|per) sample|\b(\d+) bytes each"
        for m in re.finditer(pattern, text):
            said = int(m.group(1) or m.group(3))
            want = AUX_BYTES_PER_SAMPLE if m.group(2) else GBUFFER_BYTES_PER_SAMPLE
            assert said == want, f"{path.name}: {m.group(0)!r}, the code has {want}"
            found[path.name] = found.get(path.name, 0) + 1
        for m in re.finditer(r"(\d+) MiB at (\d+)², MSAA (\d+)", text):
            mib, side, msaa = map(int, m.groups())
            want = side * side * msaa * GBUFFER_BYTES_PER_SAMPLE // MiB
            assert mib == want, f"{path.name}: {m.group(0)!r}, the code gives {want} MiB"
        for m in re.finditer(r"(\d+)² x (\d+) samples is (\d+) MiB", text):
            side, msaa, mib = map(int, m.groups())
            assert mib == side * side * msaa * GBUFFER_BYTES_PER_SAMPLE // MiB, path.name
    # the refusals hostile.py recorded: samples × bytes a sample, as cost.check words it
    for m in re.finditer(r"([\d,]+) samples a frame \(([\d.]+) GiB of G-buffer\)", _text(HOSTILE)):
        samples, gib = int(m.group(1).replace(",", "")), float(m.group(2))
        assert gib == round(samples * GBUFFER_BYTES_PER_SAMPLE / 2**30, 1), m.group(0)
        found[HOSTILE.name] = found.get(HOSTILE.name, 0) + 1
    # each says it somewhere, so a reworded figure can't slip past unread
    assert set(found) >= {"README.md", "DESIGN.md", "RENDERING.md", "HOSTILE.md", "gbuffer.py"}


def _rendering_gbuffer_formats() -> dict[str, str]:
    text = (ROOT / "docs" / "RENDERING.md").read_text()
    table = text.split("| target | format | contents |", 1)[1].split("\n\n", 1)[0]
    return dict(re.findall(r"^\| `(\w+)` \| (\w+) \|", table, re.M))


def test_the_rendering_docs_gbuffer_table_adds_up_to_the_constant():
    formats = _rendering_gbuffer_formats()
    assert formats == {"surface": "RGBA32F", "fwidth": "RG16F", "depth": "DEPTH_COMPONENT24"}
    assert sum(FORMAT_BYTES[f] for f in formats.values()) == GBUFFER_BYTES_PER_SAMPLE
    # the cost model's own account of it names the same formats
    doc = _text(ROOT / "renderer/render/cost.py")
    assert "RGBA32F surface, RG16F fwidth" in doc and not re.search(r"\bR16F\b", doc)


@pytest.mark.gl
def test_what_the_gbuffer_allocates_is_the_constant(gl_ctx):
    g = GBuffer(gl_ctx, (8, 8), 1)
    try:
        parts = {
            "surface": g.surface.components * int(g.surface.dtype[1]),
            "fwidth": g.fwidth.components * int(g.fwidth.dtype[1]),
            "depth": g.depth.components * int(g.depth.dtype[1]),
        }
    finally:
        g.release()
    assert g.depth.depth and parts == {
        name: FORMAT_BYTES[f] for name, f in _rendering_gbuffer_formats().items()
    }
    assert sum(parts.values()) == GBUFFER_BYTES_PER_SAMPLE == g.nbytes // 64


def test_architecture_names_only_helpers_schedule_js_has():
    line = next(
        line
        for line in (ROOT / "docs" / "ARCHITECTURE.md").read_text().splitlines()
        if line.strip().startswith("schedule.js")
    )
    exported = re.findall(r"^export function (\w+)", (ROOT / "web/schedule.js").read_text(), re.M)
    assert exported == ["latestOnly", "debounce", "liveRequest"]
    assert "throttle" not in line and "debounce" in line
