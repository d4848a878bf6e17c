"""Target bundles (issue 11) through real HTTP and the CLI: each engine's zip, its sidecars
parsed and checked key by key against the engines' documented importer fields (cited in
docs/FORMATS.md), and the files inside equal to the single-format exports."""

import configparser
import io
import json
import re
import zipfile

import numpy as np
import pytest
from PIL import Image

from server.cli import main

TWO_TONE = {
    "name": "Lander two-tone",
    "stops": [{"position": 0.0, "color": "#66667f"}, {"position": 0.375, "color": "#ffffff"}],
    "interpolation": "constant",
    "color_space": "srgb",
    "width": 32,
}
STEM = "lander-two-tone"

# Godot 4 ResourceImporterTexture's import options, as its class reference lists them.
GODOT_DOCUMENTED = {
    "compress/channel_pack",
    "compress/hdr_compression",
    "compress/high_quality",
    "compress/lossy_quality",
    "compress/mode",
    "compress/normal_map",
    "detect_3d/compress_to",
    "mipmaps/generate",
    "mipmaps/limit",
    "process/fix_alpha_border",
    "process/hdr_as_srgb",
    "process/hdr_clamp_exposure",
    "process/normal_map_invert_y",
    "process/premult_alpha",
    "process/size_limit",
    "roughness/mode",
    "roughness/src_normal",
}
# Their enums, from the importer's property hints (editor/import/resource_importer_texture.cpp).
GODOT_COMPRESS_MODE = [
    "Lossless",
    "Lossy",
    "VRAM Compressed",
    "VRAM Uncompressed",
    "Basis Universal",
]
GODOT_DETECT_3D = ["Disabled", "VRAM Compressed", "Basis Universal"]
GODOT_NORMAL_MAP = ["Detect", "Enable", "Disabled"]
# Unity's enums (UnityEngine.FilterMode, TextureWrapMode; UnityEditor.TextureImporterNPOTScale,
# TextureImporterCompression, TextureImporterType, TextureImporterFormat).
UNITY_FILTER = {"Point": 0, "Bilinear": 1, "Trilinear": 2}
UNITY_WRAP = {"Repeat": 0, "Clamp": 1, "Mirror": 2, "MirrorOnce": 3}
UNITY_NPOT = {"None": 0, "ToNearest": 1, "ToLarger": 2, "ToSmaller": 3}
UNITY_COMPRESSION = {"Uncompressed": 0, "Compressed": 1, "CompressedHQ": 2, "CompressedLQ": 3}
UNITY_TYPE_DEFAULT = 0
UNITY_FORMAT_AUTOMATIC = -1


@pytest.fixture(scope="module")
def client(live_server):
    with live_server.client() as c:
        yield c


def bundle(client, target: str, ramp: dict = TWO_TONE) -> tuple[zipfile.ZipFile, object]:
    r = client.post(f"api/ramps/export?format=bundle&target={target}", json=ramp)
    assert r.status_code == 200, r.text
    return zipfile.ZipFile(io.BytesIO(r.content)), r


def export(client, fmt: str, **query) -> bytes:
    q = "&".join(f"{k}={v}" for k, v in {"format": fmt, **query}.items())
    r = client.post(f"api/ramps/export?{q}", json=TWO_TONE)
    assert r.status_code == 200, r.text
    return r.content


def pixels(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))


@pytest.mark.parametrize(
    "target, names",
    [
        ("godot", [f"{STEM}.png", f"{STEM}.png.import", f"{STEM}.tres", f"{STEM}.gdshader"]),
        ("unity", [f"{STEM}.png", f"{STEM}.png.meta"]),
        ("three", [f"{STEM}.three.png", f"{STEM}.three.js"]),
        ("blender", [f"{STEM}.py"]),
        ("gl", [f"{STEM}.bin", f"{STEM}.h"]),
    ],
)
def test_bundle_files_and_name(client, target, names):
    z, r = bundle(client, target)
    assert r.headers["content-type"] == "application/zip"
    assert f'filename="{STEM}.{target}.zip"' in r.headers["content-disposition"]
    assert z.namelist() == [*names, "README.md"]
    assert z.testzip() is None
    readme = z.read("README.md").decode()
    assert all(name in readme for name in names), "the README names every file it explains"
    again = client.post(f"api/ramps/export?format=bundle&target={target}", json=TWO_TONE)
    assert again.content == r.content, "the same ramp gives the same bytes"


def test_bundle_target_errors(client):
    r = client.post("api/ramps/export?format=bundle", json=TWO_TONE)
    assert r.status_code == 422 and r.json()["error"]["field"] == "target"
    assert "godot, unity, three, blender, gl" in r.json()["error"]["message"]
    r = client.post("api/ramps/export?format=bundle&target=unreal", json=TWO_TONE)
    assert r.status_code == 422 and r.json()["error"]["field"] == "target"
    assert "'unreal'" in r.json()["error"]["message"]


def test_godot_import_sidecar_key_by_key(client):
    z, _ = bundle(client, "godot")
    ini = configparser.ConfigParser(interpolation=None)
    ini.optionxform = str  # Godot's keys are case-sensitive
    ini.read_string(z.read(f"{STEM}.png.import").decode())
    assert ini.sections() == ["remap", "deps", "params"]
    assert dict(ini["remap"]) == {"importer": '"texture"', "type": '"CompressedTexture2D"'}
    assert ini["deps"]["source_file"] == f'"res://{STEM}.png"'
    params = dict(ini["params"])
    assert set(params) == GODOT_DOCUMENTED, "every documented option, and only those"
    assert GODOT_COMPRESS_MODE[int(params["compress/mode"])] == "Lossless"
    assert params["mipmaps/generate"] == "false"
    assert GODOT_DETECT_3D[int(params["detect_3d/compress_to"])] == "Disabled"
    assert GODOT_NORMAL_MAP[int(params["compress/normal_map"])] == "Disabled"
    assert params["process/size_limit"] == "0", "no downscaling"
    assert params["process/fix_alpha_border"] == "false", "texels with alpha 0 keep their colour"
    assert params["process/premult_alpha"] == "false"
    assert params["roughness/src_normal"] == '""'


def test_godot_files_equal_the_formats_and_shader_samples_nearest(client):
    z, _ = bundle(client, "godot")
    assert z.read(f"{STEM}.png") == export(client, "png")
    assert z.read(f"{STEM}.tres") == export(client, "tres")
    shader = z.read(f"{STEM}.gdshader").decode()
    assert "shader_type spatial;" in shader
    uniform = re.search(r"uniform sampler2D ramp\s*:\s*([^;]+);", shader).group(1)
    assert {h.strip() for h in uniform.split(",")} == {
        "source_color",
        "filter_nearest",
        "repeat_disable",
    }
    assert "clamp(dot(NORMAL, LIGHT), 0.0, 1.0)" in shader, "u = max(N·L, 0), our mapping"
    assert "texture(ramp, vec2(u, 0.5))" in shader


def parse_unity_yaml(text: str) -> dict:
    """The block YAML subset Unity writes in .meta files: nested mappings by indentation,
    ``- `` lists of mappings, scalars, and the empty flow values ``{}`` and ``[]``."""

    def scalar(value: str):
        value = value.strip()
        if value in ("{}", "[]", ""):
            return {"{}": {}, "[]": [], "": None}[value]
        return (
            int(value)
            if re.fullmatch(r"-?\d+", value)
            else float(value)
            if re.fullmatch(r"-?\d+\.\d*", value)
            else value
        )

    root: dict = {}
    stack: list[tuple[int, object]] = [(-1, root)]
    lines = [ln for ln in text.splitlines() if ln.strip()]
    for n, line in enumerate(lines):
        indent = len(line) - len(line.lstrip(" "))
        body = line.strip()
        while stack[-1][0] >= indent and not (
            body.startswith("- ") and isinstance(stack[-1][1], list) and stack[-1][0] == indent
        ):
            stack.pop()
        parent = stack[-1][1]
        if body.startswith("- "):
            assert isinstance(parent, list), f"line {n + 1}: a list item outside a list"
            item: dict = {}
            parent.append(item)
            stack.append((indent + 1, item))
            body, indent = body[2:], indent + 2
            parent = item
        key, sep, value = body.partition(":")
        assert sep, f"line {n + 1}: expected key: value, got {body!r}"
        if value.strip():
            parent[key] = scalar(value)
            continue
        nxt = lines[n + 1] if n + 1 < len(lines) else ""
        child: object = [] if nxt.strip().startswith("- ") else {}
        if nxt and len(nxt) - len(nxt.lstrip(" ")) <= indent and not isinstance(child, list):
            parent[key] = None  # "userData:" with nothing under it
            continue
        parent[key] = child
        stack.append((indent, child))
    return root


def test_unity_meta_key_by_key(client):
    z, _ = bundle(client, "unity")
    meta = parse_unity_yaml(z.read(f"{STEM}.png.meta").decode())
    assert meta["fileFormatVersion"] == 2
    assert re.fullmatch(r"[0-9a-f]{32}", str(meta["guid"]))
    ti = meta["TextureImporter"]
    assert ti["textureType"] == UNITY_TYPE_DEFAULT
    assert ti["textureShape"] == 1, "TextureImporterShape.Texture2D"
    assert ti["mipmaps"]["enableMipMap"] == 0
    assert ti["mipmaps"]["sRGBTexture"] == 1
    settings = ti["textureSettings"]
    assert settings["filterMode"] == UNITY_FILTER["Point"]
    assert settings["wrapU"] == settings["wrapV"] == settings["wrapW"] == UNITY_WRAP["Clamp"]
    assert ti["nPOTScale"] == UNITY_NPOT["None"]
    assert ti["maxTextureSize"] >= 256, "no downscaling of the strip"
    (default,) = [p for p in ti["platformSettings"] if p["buildTarget"] == "DefaultTexturePlatform"]
    assert default["textureCompression"] == UNITY_COMPRESSION["Uncompressed"]
    assert default["textureFormat"] == UNITY_FORMAT_AUTOMATIC
    assert default["maxTextureSize"] >= 256
    assert default["overridden"] == 0


def test_unity_png_is_half_lambert_256_by_4(client):
    z, _ = bundle(client, "unity")
    px = pixels(z.read(f"{STEM}.png"))
    assert px.shape == (4, 256, 4)
    assert (px == px[:1]).all(), "identical rows"
    # Half-Lambert: texel i shows the clamped ramp at max(2(i + 0.5)/256 − 1, 0), which
    # reaches 0.375 at i = 176.
    dark = np.all(px[0, :, :3] == (0x66, 0x66, 0x7F), axis=1)
    assert dark[:176].all() and not dark[176:].any()
    readme = z.read("README.md").decode()
    assert "URP" in readme and "Built-in render pipeline" in readme


def test_three_files(client):
    z, _ = bundle(client, "three")
    assert z.read(f"{STEM}.three.png") == export(client, "three")
    module = z.read(f"{STEM}.three.js").decode()
    assert "import * as THREE from 'three';" in module
    assert f"new URL('./{STEM}.three.png', import.meta.url)" in module
    assert "texture.colorSpace = THREE.SRGBColorSpace;" in module
    assert "texture.minFilter = THREE.NearestFilter;" in module
    assert "texture.magFilter = THREE.NearestFilter;" in module
    assert "texture.generateMipmaps = false;" in module
    assert "new THREE.MeshToonMaterial(" in module


def test_blender_bundle_and_format(client):
    z, _ = bundle(client, "blender")
    r = client.post("api/ramps/export?format=blender", json=TWO_TONE)
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("text/x-python")
    assert f'filename="{STEM}.py"' in r.headers["content-disposition"]
    assert z.read(f"{STEM}.py") == r.content
    script = r.content.decode()
    compile(script, f"{STEM}.py", "exec")  # valid Python (Blender runs it: test_formats_blender.py)
    assert "INTERPOLATION = 'CONSTANT'" in script
    assert "    (0.0, (0.4, 0.4, 0.49803922, 1.0)),\n    (0.375, (1.0, 1.0, 1.0, 1.0))" in script


def test_gl_files(client):
    z, _ = bundle(client, "gl")
    texels = np.frombuffer(z.read(f"{STEM}.bin"), dtype="<f4").reshape(32, 4)
    want = np.array(
        client.post("api/ramps/sample", json={**TWO_TONE, "encoding": "linear"}).json()["texels"],
        dtype=np.float32,
    )
    assert np.array_equal(texels, want), "linear float32, as glTexImage1D(..., GL_FLOAT) takes"
    header = z.read(f"{STEM}.h").decode()
    assert "#define LANDER_TWO_TONE_WIDTH 32" in header
    assert "lander_two_tone_color(float u)" in header
    assert "GL_RGBA32F, 32, 0, GL_RGBA, GL_FLOAT" in z.read("README.md").decode()


def test_blender_past_32_stops_writes_the_table_image(client):
    many = {
        **TWO_TONE,
        "stops": [{"position": i / 40, "color": f"#{i * 6:02x}0000"} for i in range(40)],
    }
    r = client.post("api/ramps/export?format=blender", json=many)
    assert r.status_code == 200, r.text
    script = r.content.decode()
    compile(script, f"{STEM}.py", "exec")
    assert "INTERPOLATION = 'CLOSEST'" in script  # an image texture, Closest (Blender renders it:
    # tests/test_target_blender.py)
    z, _ = bundle(client, "blender", many)
    readme = z.read("README.md").decode()
    assert "**Light it with one Sun of strength 1 and a black world**" in readme
    assert "past 32 stops an\nimage of the table with Closest interpolation" in readme


@pytest.mark.parametrize("flag", [["--target", "godot"], ["-O", "target=godot"]])
def test_cli_bundle(client, tmp_path, flag):
    out = tmp_path / "b.zip"
    assert main(["export", "lander-two-tone", "-f", "bundle", *flag, "-o", str(out)]) == 0
    ours = zipfile.ZipFile(out)
    theirs, _ = bundle(client, "godot", json.loads(export(client, "json")))
    assert {n: ours.read(n) for n in ours.namelist()} == {
        n: theirs.read(n) for n in theirs.namelist()
    }


def test_cli_bundle_without_target(capsys, tmp_path):
    assert main(["export", "lander-two-tone", "-f", "bundle", "-o", str(tmp_path / "b")]) == 2
    assert "target" in capsys.readouterr().err
