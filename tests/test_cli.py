"""The ``shade-table`` command as a pipeline uses it: exit codes, one-line errors, real files."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from server.cli import main

LANDER_DEFAULT = [0.4] * 8 + [0.9] * 21 + [1.0] * 3


def shd_values(text: str) -> list[float]:
    return [float(line) for line in text.splitlines() if line.strip()]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """The installed entry point in a child process, to see exactly what a user sees."""
    code = "import sys; from server.cli import main; sys.exit(main())"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)


def test_presets_lists_lander_tables(capsys):
    assert main(["presets"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert {"lander-two-tone", "lander-default", "lander-oneshad"} <= set(names)


def test_presets_json_is_ramp_documents(capsys):
    assert main(["presets", "--json"]) == 0
    docs = json.loads(capsys.readouterr().out)
    two_tone = next(d for d in docs if d["id"] == "lander-two-tone")
    assert two_tone["version"] == 1
    assert [s["position"] for s in two_tone["stops"]] == [0.0, 0.375]


def test_export_lander_default_as_shd_gives_his_numbers(tmp_path):
    out = tmp_path / "default.shd"
    assert main(["export", "lander-default", "-f", "shd", "-o", str(out)]) == 0
    assert shd_values(out.read_text()) == LANDER_DEFAULT


def test_export_ramp_json_file_to_png_strip(tmp_path):
    from PIL import Image

    doc = {"stops": [{"position": 0, "color": "#66667f"}, {"position": 0.375, "color": "#ffffff"}]}
    src = tmp_path / "two-tone.json"
    src.write_text(json.dumps(doc))
    out = tmp_path / "two-tone.png"
    assert main(["export", str(src), "-f", "png", "-o", str(out)]) == 0
    with Image.open(out) as image:
        assert image.size == (32, 1)
        pixels = [image.convert("RGBA").getpixel((x, 0)) for x in range(32)]
    assert pixels[:12] == [(0x66, 0x66, 0x7F, 255)] * 12
    assert pixels[12:] == [(255, 255, 255, 255)] * 20


def test_convert_corpus_shd_through_godot_and_back(corpus, tmp_path):
    source = corpus / "lander" / "oneshad.shd"
    tres = tmp_path / "oneshad.tres"
    back = tmp_path / "oneshad.shd"
    assert main(["convert", str(source), str(tres)]) == 0
    assert "GradientTexture1D" in tres.read_text()
    assert main(["convert", str(tres), str(back)]) == 0
    assert shd_values(back.read_text()) == shd_values(source.read_text())


def test_convert_to_stdout(capsys, corpus):
    assert main(["convert", str(corpus / "lander" / "oneshad.shd"), "-", "--to", "glsl"]) == 0
    glsl = capsys.readouterr().out
    assert "const" in glsl
    assert glsl.count("vec4(") >= 32  # one per texel of Lander's 32-line table


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["export", "lander-two-tone", "-f", "nope", "-o", "x"], "nope"),
        (["export", "no-such-preset", "-f", "png", "-o", "x"], "no-such-preset"),
        (["export", "missing.json", "-f", "png", "-o", "x"], "missing.json"),
        (["export", "lander-two-tone", "-f", "png", "-o", "x", "-w", "1"], "width"),
        (["export", "lander-two-tone", "-f", "png", "-o", "x", "-O", "height"], "KEY=VALUE"),
    ],
)
def test_bad_arguments_fail_with_one_line(args, fragment, tmp_path):
    result = run_cli(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    assert fragment in lines[0]
    assert not (tmp_path / "x").exists()


def test_malformed_ramp_file_names_the_field(tmp_path):
    src = tmp_path / "bad.json"
    src.write_text(json.dumps({"stops": [{"position": 0, "color": "#fff"}]}))
    result = run_cli("export", str(src), "-f", "png", "-o", str(tmp_path / "out.png"))
    assert result.returncode == 2
    assert "stops[0].color" in result.stderr
    assert "Traceback" not in result.stderr


def test_garbage_shd_names_the_line(tmp_path):
    src = tmp_path / "bad.shd"
    src.write_text("0.4\n0.4\nabc\n")
    result = run_cli("convert", str(src), str(tmp_path / "out.png"))
    assert result.returncode == 2
    assert "line 3" in result.stderr
    assert "Traceback" not in result.stderr


def test_render_not_json_ramp_dir_is_error(tmp_path):
    result = run_cli("render", "x.obj", "-o", str(tmp_path), "--size", "big")
    assert result.returncode == 2
    assert "--size" in result.stderr


def _has_gl() -> bool:
    try:
        from renderer.gl.context import create_context

        create_context().release()
        return True
    except Exception:
        return False


@pytest.mark.gl
def test_render_batch_skips_bad_file_and_renders_the_rest(corpus, tmp_path):
    if not _has_gl():
        from tests.conftest import skip_or_fail

        skip_or_fail("no EGL context")
    good = corpus / "lander" / "Donut.obj"
    bad = corpus / "bad" / "malformed.obj"
    out = tmp_path / "previews"
    result = run_cli(
        "render",
        str(good),
        str(bad),
        "--ramp",
        "lander-oneshad",
        "-o",
        str(out),
        "--size",
        "128x128",
        "-q",
    )
    assert result.returncode == 1
    assert "malformed.obj" in result.stderr
    assert "rendered 1 of 2" in result.stderr
    assert Path(out / "Donut.png").is_file()


@pytest.mark.gl
@pytest.mark.slow
def _worker_processes(pid: int) -> list[str]:
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    return [c for c in children if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]


def test_serve_with_two_workers_prints_the_url_and_renders(tmp_path):
    """The README's first command: a printed URL, the editor, and renders from each process."""
    import socket
    import time

    import httpx

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from server.cli import main; sys.exit(main())",
            "serve",
            "--port",
            str(port),
            "--data-dir",
            str(tmp_path),
            "--workers",
            "2",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip() == f"shade-table editor: http://127.0.0.1:{port}/"
        deadline = time.monotonic() + 60
        while True:
            try:
                health = httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=5)
                if health.status_code == 200:
                    break
            except httpx.TransportError:
                pass
            assert time.monotonic() < deadline, "the server did not come up"
            time.sleep(0.2)
        if not health.json()["renderer"]:
            from tests.conftest import skip_or_fail

            skip_or_fail("no EGL renderer in the served process")
        # The first worker may answer before the second has finished starting (on a busy
        # machine it can take seconds): wait for both, within the same deadline.
        while len(_worker_processes(proc.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert len(_worker_processes(proc.pid)) == 2, (
            "one process per worker, each with its own GL context"
        )
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=60) as client:
            assert "<ramp-editor" in client.get("/").text
            for _ in range(4):
                r = client.post("/api/render", json={"mesh": "sphere", "size": [64, 64]})
                assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    finally:
        proc.terminate()
        proc.wait(30)
        proc.stdout.close()
