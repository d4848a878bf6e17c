"""Ramp file formats: round trips, Lander's corpus, structure, and damaged input."""

import io
import json
import re
import struct
import subprocess
import zlib

import numpy as np
import pytest
from PIL import Image

from renderer import formats
from renderer.errors import FormatError, LimitError, UnsupportedFormatError
from renderer.formats.base import shortest_level
from renderer.formats.godot import read_tres
from renderer.ramp.color import parse_hex
from renderer.ramp.model import Ramp, Stop, sample
from renderer.ramp.presets import PRESETS

LANDER_DEFAULT = [0.4] * 8 + [0.9] * 21 + [1.0] * 3


def hexramp(stops, interpolation="constant", color_space="srgb", width=32, name="t"):
    return Ramp.create(
        [Stop(p, parse_hex(c)) for p, c in stops], interpolation, color_space, width, name
    )


HEX_RAMPS = {
    "two-tone": hexramp([(0, "#66667f"), (0.375, "#ffffff")]),
    "bands-alpha": hexramp(
        [
            (0.1, "#20304080"),
            (0.3, "#ff0000"),
            (0.3, "#00ff00"),
            (0.77, "#0000ffcc"),
            (1.0, "#ffffff"),
        ],
        width=57,
    ),
    "linear": hexramp([(0, "#000000"), (0.5, "#ff8800"), (1, "#ffffff")], "linear", width=16),
    "linear-hard-edge": hexramp(
        [(0.2, "#000000"), (0.5, "#ff0000"), (0.5, "#0000ff"), (0.9, "#ffffff")], "linear", width=40
    ),
    "smooth": hexramp([(0, "#101010"), (0.6, "#eeeeee")], "smooth", width=32),
    "cubic-oklab": hexramp(
        [(0, "#2040c0"), (0.3, "#ffffff"), (1, "#c04020")], "cubic", "oklab", width=24
    ),
    "linear-light": hexramp([(0, "#000000"), (1, "#ffffff")], "linear", "linear", width=256),
}
GREY_RAMPS = {
    "lander-default": PRESETS["lander-default"],
    "lander-oneshad": PRESETS["lander-oneshad"],
    "grey-alpha": Ramp.create(
        [Stop(0, (0.25, 0.25, 0.25, 0.0)), Stop(0.6, (0.75,) * 3 + (1,))], width=20
    ),
    "grey-linear": Ramp.create(
        [Stop(0, (0.1, 0.1, 0.1, 1)), Stop(1, (0.9, 0.9, 0.9, 1))], "linear", width=33
    ),
}
ALL = {**HEX_RAMPS, **GREY_RAMPS, **{f"preset-{k}": v for k, v in PRESETS.items()}}


def round_trip(ramp, name, **options):
    return formats.read(formats.write(ramp, name, **options), name)


# --- registry ------------------------------------------------------------------------------


def test_registry():
    assert set(formats.names()) == {
        "json",
        "png",
        "png16",
        "bin",
        "npy",
        "shd",
        "ggr",
        "tres",
        "css",
        "glsl",
        "hlsl",
        "h",
        "three",
        "matcap",
        "blender",
        "bundle",
        "atlas",
        "tam",
    }
    assert set(formats.readable()) == {"json", "png", "shd", "ggr", "tres"}
    for name, fmt in formats.FORMATS.items():
        assert fmt.name == name and fmt.extension.startswith(".") and fmt.description
        assert formats.FORMATS[name].describe()["readable"] == (fmt.read is not None)


@pytest.mark.parametrize(
    ("path", "name"),
    [
        ("a.ggr", "ggr"),
        ("dir/Toon.TRES", "tres"),
        ("x.shd", "shd"),
        ("x.png", "png"),
        ("x.three.png", "three"),
        ("x.16.png", "png16"),
        ("x.json", "json"),
        ("x.bin", "bin"),
        ("x.npy", "npy"),
        ("x.css", "css"),
        ("x.glsl", "glsl"),
        ("x.hlsl", "hlsl"),
        ("x.h", "h"),
    ],
)
def test_format_for_path(path, name):
    assert formats.format_for_path(path) == name


def test_every_format_downloads_under_a_name_that_is_its_own():
    """A file saved under its format's extension is read back as that format (three.js's and
    the 16-bit strip are PNGs too, and were both saved as ``.png``: a re-import read them as
    the 8-bit strip, and two exports overwrote each other)."""
    extensions = {}
    for name, fmt in formats.FORMATS.items():
        ext = fmt.extension
        extensions.setdefault(ext, name)
        if ext.endswith(".zip"):  # archives of other formats' files: nothing imports them
            continue
        assert formats.format_for_path(f"toon{ext}") == name, ext
        assert formats.name_from_path(f"toon{ext}") == "toon"
    assert len(extensions) == len(formats.FORMATS)


def test_unknown_format_and_extension():
    with pytest.raises(UnsupportedFormatError) as info:
        formats.write(PRESETS["gooch"], "tga")
    assert "'tga'" in info.value.message and "ggr" in info.value.message
    with pytest.raises(UnsupportedFormatError) as info:
        formats.format_for_path("ramp.tga")
    assert "'.tga'" in info.value.message
    with pytest.raises(UnsupportedFormatError):
        formats.read(b"x", "css")


def test_options():
    r = HEX_RAMPS["two-tone"]
    assert len(formats.write(r, "bin", channels="3", width="64")) == 64 * 3 * 4
    with pytest.raises(FormatError) as info:
        formats.write(r, "bin", colour=3)
    assert info.value.field == "colour" and "channels" in info.value.message
    with pytest.raises(FormatError) as info:
        formats.write(r, "bin", channels=5)
    assert info.value.field == "channels"
    with pytest.raises(LimitError):
        formats.write(r, "png", height=100000)
    with pytest.raises(LimitError):
        formats.write(r, "png", width=10000)


# --- exact round trips ---------------------------------------------------------------------


@pytest.mark.parametrize("key", sorted(HEX_RAMPS))
@pytest.mark.parametrize("name", ["json", "png", "ggr", "tres"])
def test_round_trip_hex_ramps(name, key):
    ramp = HEX_RAMPS[key]
    back = round_trip(ramp, name)
    assert back.width == ramp.width
    if name == "png" and ramp.interpolation != "constant":
        # An 8-bit strip holds interpolated texels to the nearest level: exact at 8 bits.
        assert np.array_equal(_levels(sample(back)), _levels(sample(ramp))), key
    else:
        assert np.array_equal(sample(back), sample(ramp)), (name, key)


def _levels(table):
    return np.round(table.astype(np.float64) * 255)


@pytest.mark.parametrize("key", sorted(ALL))
@pytest.mark.parametrize("name", ["ggr", "tres"])
def test_round_trip_exact_documents(name, key):
    # ggr and tres carry the exact ramp: document and table come back unchanged.
    ramp = ALL[key]
    back = round_trip(ramp, name)
    assert back == ramp
    assert np.array_equal(sample(back), sample(ramp))


@pytest.mark.parametrize("key", sorted(GREY_RAMPS))
def test_round_trip_shd(key):
    ramp = GREY_RAMPS[key]
    back = round_trip(ramp, "shd")
    assert back.width == ramp.width
    assert np.array_equal(sample(back), sample(ramp))


@pytest.mark.parametrize("key", sorted(ALL))
def test_png_round_trip_is_byte_stable(key):
    data = formats.write(ALL[key], "png")
    again = formats.write(formats.read(data, "png"), "png")
    assert _pixels(again) == _pixels(data)


def _pixels(png: bytes) -> bytes:
    return Image.open(io.BytesIO(png)).convert("RGBA").tobytes()


def test_png_import_styles():
    # Runs -> constant; a smooth strip -> linear, simplified to its straight pieces.
    assert round_trip(HEX_RAMPS["two-tone"], "png").interpolation == "constant"
    back = round_trip(hexramp([(0, "#000000"), (1, "#ffffff")], "linear", width=256), "png")
    assert back.interpolation == "linear" and len(back.stops) < 10


def test_png_height():
    data = formats.write(HEX_RAMPS["linear"], "png", height=8)
    image = Image.open(io.BytesIO(data))
    assert image.size == (16, 8) and image.mode == "RGBA"
    rows = np.asarray(image)
    assert np.all(rows == rows[0])
    assert np.array_equal(
        _levels(sample(formats.read(data, "png"))), _levels(sample(HEX_RAMPS["linear"]))
    )


# --- Lander's numbers and the corpus -------------------------------------------------------


def test_lander_default_numbers():
    text = "\n".join(str(v) for v in LANDER_DEFAULT) + "\n"
    ramp = formats.read(text.encode(), "shd")
    assert ramp.interpolation == "constant" and ramp.width == 32 and len(ramp.stops) == 3
    assert sample(ramp)[:, 0].tolist() == np.float32(LANDER_DEFAULT).tolist()
    assert formats.write(ramp, "shd").decode().split() == [str(v) for v in LANDER_DEFAULT]
    # ... and through a JSON document (hex colours) and back.
    via_json = formats.read(formats.write(ramp, "json"), "json")
    assert formats.write(via_json, "shd").decode().split() == [str(v) for v in LANDER_DEFAULT]


@pytest.mark.parametrize("filename", ["oneshad.shd", "gradient.shd", "two-column.shd"])
def test_corpus_shd_value_for_value(corpus, filename):
    raw = (corpus / "lander" / filename).read_bytes()
    rows = [line.split() for line in raw.decode().splitlines() if line.strip()]
    ramp = formats.read(raw, "shd")
    assert ramp.width == len(rows) == 32
    table = sample(ramp)
    expected_grey = [float(r[0]) for r in rows]
    assert table[:, 0].tolist() == np.float32(expected_grey).tolist()
    out = [line.split() for line in formats.write(ramp, "shd").decode().splitlines()]
    assert [[float(v) for v in r] for r in out] == [[float(v) for v in r] for r in rows]
    if filename != "two-column.shd":
        assert out == rows  # the same text, number for number
    via_json = formats.read(formats.write(ramp, "json"), "json")
    assert formats.write(via_json, "shd") == formats.write(ramp, "shd")


def test_corpus_two_column_alpha(corpus):
    ramp = formats.read((corpus / "lander" / "two-column.shd").read_bytes(), "shd")
    t = sample(ramp)
    assert t[:19, 3].tolist() == [0.0] * 19 and t[19:, 3].tolist() == [1.0] * 13
    assert t[:8, 0].tolist() == [np.float32(0.8)] * 8


def test_corpus_gradient_blank_trailing_line(corpus):
    raw = (corpus / "lander" / "gradient.shd").read_bytes()
    assert raw.endswith(b"\n\n")
    assert formats.read(raw, "shd").width == 32


def test_shd_crlf_tabs_spaces_bom():
    lines = ["0.4\t 0.5", "  0.4  0.5 ", "1.0 1"] * 2
    data = ("\ufeff" + "\r\n".join(lines) + "\r\n\r\n").encode()
    ramp = formats.read(data, "shd")
    t = sample(ramp)
    assert t[:, 0].tolist() == np.float32([0.4, 0.4, 1.0] * 2).tolist()
    assert t[:, 3].tolist() == [0.5, 0.5, 1.0] * 2


def test_shd_writer_numbers():
    assert shortest_level(230 / 255) == "0.9"
    assert shortest_level(1.0) == "1.0" and shortest_level(0.0) == "0.0"
    assert shortest_level(np.float32(0.05)) == "0.05"
    assert shortest_level(np.float32(0.123456)) == "0.123456"
    assert shortest_level(128 / 255) == "0.5"  # round(127.5) == 128, as format_hex rounds
    assert shortest_level(127 / 255) == "0.498"
    # A coloured ramp is written as its luminance; an opaque one has one column.
    text = formats.write(hexramp([(0, "#ff0000"), (0.5, "#ffffff")], width=4), "shd").decode()
    assert text.split("\n")[2:4] == ["1.0", "1.0"] and "\t" not in text


# --- structure of tres and ggr -------------------------------------------------------------


def test_tres_structure():
    text = formats.write(HEX_RAMPS["two-tone"], "tres").decode()
    lines = text.splitlines()
    assert lines[0] == '[gd_resource type="GradientTexture1D" load_steps=2 format=3]'
    sub = next(line for line in lines if line.startswith("[sub_resource"))
    sub_id = sub.split('id="')[1].rstrip('"]')
    assert sub.startswith('[sub_resource type="Gradient" id="Gradient_')
    props = dict(line.split(" = ", 1) for line in lines if " = " in line)
    assert props["interpolation_mode"] == "1"
    assert props["interpolation_color_space"] == "0"
    assert props["gradient"] == f'SubResource("{sub_id}")'
    assert props["width"] == "32"
    offsets = [float(v) for v in props["offsets"][len("PackedFloat32Array(") : -1].split(",")]
    colors = [float(v) for v in props["colors"][len("PackedColorArray(") : -1].split(",")]
    assert len(colors) == 4 * len(offsets) == 8
    # Godot samples texel i at i / 31: the edge sits halfway between samples 11 and 12.
    assert offsets == [0.0, pytest.approx(11.5 / 31, abs=1e-7)]
    godot = [1 if i / 31 >= offsets[1] else 0 for i in range(32)]
    assert godot == [0] * 12 + [1] * 20
    meta = json.loads(json.loads(props["metadata/shade_table"]))
    assert meta["interpolation"] == "constant" and meta["width"] == 32


def test_tres_modes_and_spaces():
    for ramp, mode, space in [
        (HEX_RAMPS["linear"], "0", "0"),
        (HEX_RAMPS["cubic-oklab"], "2", "2"),
        (HEX_RAMPS["linear-light"], "0", "1"),
    ]:
        props = dict(
            line.split(" = ", 1)
            for line in formats.write(ramp, "tres").decode().splitlines()
            if " = " in line
        )
        assert (props["interpolation_mode"], props["interpolation_color_space"]) == (mode, space)


def test_tres_linear_offsets_match_godot_sampling():
    # Godot's texel i at offset i / (W - 1) must see what our texel centre (i + 0.5) / W sees.
    ramp = HEX_RAMPS["linear"]
    props = dict(
        line.split(" = ", 1)
        for line in formats.write(ramp, "tres").decode().splitlines()
        if " = " in line
    )
    offsets = np.array([float(v) for v in props["offsets"][19:-1].split(",")])
    reds = np.array([float(v) for v in props["colors"][17:-1].split(",")])[0::4]
    godot = np.interp(np.arange(16) / 15, offsets, reds)
    assert godot == pytest.approx(sample(ramp)[:, 0], abs=1e-6)


def test_tres_godot_native_file():
    # Written by Godot: defaults omitted (linear, sRGB, width 256), no metadata.
    text = """[gd_resource type="GradientTexture1D" load_steps=2 format=3 uid="uid://c8v"]

[sub_resource type="Gradient" id="Gradient_abcde"]
offsets = PackedFloat32Array(0, 0.5, 1)
colors = PackedColorArray(0, 0, 0, 1, 1, 0, 0, 1, 1, 1, 1, 1)

[resource]
gradient = SubResource("Gradient_abcde")
"""
    ramp = read_tres(text.encode())
    assert (ramp.interpolation, ramp.color_space, ramp.width) == ("linear", "srgb", 256)
    assert [s.position for s in ramp.stops] == pytest.approx([0.5 / 256, 0.5, 1 - 0.5 / 256])
    t = sample(ramp)
    assert t[0, 0] == 0 and t[-1].tolist() == [1, 1, 1, 1]  # Godot's first and last texels
    # Edited in Godot after export: the metadata no longer matches and the gradient wins.
    data = formats.write(HEX_RAMPS["two-tone"], "tres").decode()
    edited = data.replace("interpolation_mode = 1", "interpolation_mode = 0")
    assert formats.read(edited.encode(), "tres").interpolation == "linear"


def test_tres_bare_gradient():
    text = """[gd_resource type="Gradient" format=3]

[resource]
interpolation_mode = 1
offsets = PackedFloat32Array(0, 0.375)
colors = PackedColorArray(0.4, 0.4, 0.5, 1, 1, 1, 1, 1)
"""
    ramp = formats.read(text.encode(), "tres")
    assert [s.position for s in ramp.stops] == [0.0, 0.375] and ramp.width == 32


def test_ggr_structure():
    ramp = hexramp([(0, "#000000"), (0.25, "#808080"), (0.75, "#ffffff")], width=32)
    lines = formats.write(ramp, "ggr").decode().splitlines()
    assert lines[0] == "GIMP Gradient" and lines[1] == "Name: t" and lines[2] == "2"
    segs = [line.split() for line in lines[3:5]]
    assert all(len(s) == 15 for s in segs)
    left, middle, right = (float(v) for v in segs[0][:3])
    assert (left, middle, right) == (0.0, 0.25, 0.5)  # step on the edge, meets mid-band
    assert [float(v) for v in segs[1][:3]] == [0.5, 0.75, 1.0]
    assert segs[0][11:13] == ["5", "0"]  # step blending, RGB
    assert lines[5].startswith("# shade-table {")
    # Linear: one linear segment per pair of stops, flat ends.
    lines = formats.write(HEX_RAMPS["linear-hard-edge"], "ggr").decode().splitlines()
    kinds = [
        (float(s.split()[0]), float(s.split()[2]), s.split()[11])
        for s in lines[3 : 3 + int(lines[2])]
    ]
    assert kinds == [(0.0, 0.2, "0"), (0.2, 0.5, "0"), (0.5, 0.9, "0"), (0.9, 1.0, "0")]


def test_ggr_from_gimp():
    # As GIMP saves it: no trailer, %f numbers, a linear, a step and a sine segment.
    text = """GIMP Gradient
Name: From GIMP
2
0.000000 0.250000 0.500000 0.000000 0.000000 0.000000 1.000000 1.000000 0.000000 0.000000 1.000000 0 0 0 0
0.500000 0.750000 1.000000 1.000000 0.000000 0.000000 1.000000 1.000000 1.000000 1.000000 1.000000 0 0 0 0
"""  # noqa: E501
    ramp = formats.read(text.encode(), "ggr")
    assert ramp.name == "From GIMP" and ramp.interpolation == "linear" and ramp.width == 32
    assert [s.position for s in ramp.stops] == [0.0, 0.5, 1.0]
    steps = text.replace(" 0 0 0 0\n", " 5 0 0 0\n")
    ramp = formats.read(steps.encode(), "ggr")
    assert ramp.interpolation == "constant"
    assert [(s.position, s.color[:3]) for s in ramp.stops] == [
        (0.0, (0, 0, 0)),
        (0.25, (1, 0, 0)),
        (0.75, (1, 1, 1)),
    ]
    sine = text.replace(" 0 0 0 0\n", " 2 0\n")
    assert formats.read(sine.encode(), "ggr").interpolation == "smooth"
    curved = text.replace(" 0 0 0 0\n", " 1 1\n")
    assert len(formats.read(curved.encode(), "ggr").stops) > 10


def test_ggr_trailer_ignored_when_segments_changed():
    data = formats.write(HEX_RAMPS["smooth"], "ggr").decode()
    assert " 2 0 0 0" in data  # smooth -> sine segments
    edited = data.replace(" 2 0 0 0", " 0 0 0 0")
    assert formats.read(edited.encode(), "ggr").interpolation == "linear"


# --- write-only formats --------------------------------------------------------------------


def test_bin_and_npy():
    ramp = HEX_RAMPS["bands-alpha"]
    table = sample(ramp)
    data = formats.write(ramp, "bin")
    assert np.array_equal(np.frombuffer(data, "<f4").reshape(-1, 4), table)
    rgb = np.frombuffer(formats.write(ramp, "bin", channels=3, encoding="linear"), "<f4")
    assert np.array_equal(rgb.reshape(-1, 3), sample(ramp, encoding="linear")[:, :3])
    assert struct.unpack("<f", data[:4])[0] == table[0, 0]
    array = np.load(io.BytesIO(formats.write(ramp, "npy")), allow_pickle=False)
    assert array.dtype == np.float32 and array.shape == (57, 4)
    assert np.array_equal(array, table)


def test_png16():
    ramp = HEX_RAMPS["smooth"]
    data = formats.write(ramp, "png16", height=2)
    assert data.startswith(b"\x89PNG\r\n\x1a\n")
    chunks, pos = {}, 8
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos : pos + 8])
        payload = data[pos + 8 : pos + 8 + length]
        crc = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])[0]
        assert crc == zlib.crc32(kind + payload)
        chunks.setdefault(kind, b"")
        chunks[kind] += payload
        pos += 12 + length
    w, h, depth, colour = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    assert (w, h, depth, colour) == (32, 2, 16, 6)
    raw = zlib.decompress(chunks[b"IDAT"])
    row = np.frombuffer(raw[1 : 1 + 32 * 8], ">u2").reshape(32, 4)
    assert np.array_equal(row, np.round(sample(ramp).astype(np.float64) * 65535))
    assert Image.open(io.BytesIO(data)).size == (32, 2)  # Pillow reads it too


def test_three():
    ramp = PRESETS["lander-oneshad"]
    data = formats.write(ramp, "three")
    image = Image.open(io.BytesIO(data))
    assert image.size == (32, 1)
    assert "SRGBColorSpace" in image.text["Comment"] and "NearestFilter" in image.text["Comment"]
    red = np.asarray(image.convert("RGBA"))[0, :, 0]
    # Half-Lambert: the back half (u' < 0.5) is the shadow; the edge moves to 0.5 + 0.4375 / 2.
    expected = np.round(sample(ramp, mapping="half_lambert")[:, 0].astype(np.float64) * 255)
    assert red.tolist() == expected.tolist()
    assert red[:23].tolist() == [102] * 23 and red[23:].tolist() == [255] * 9
    # A coloured ramp is written as its luminance in every channel.
    image = Image.open(io.BytesIO(formats.write(PRESETS["lander-two-tone"], "three")))
    assert np.asarray(image.convert("RGBA"))[0, 0].tolist() == [104, 104, 104, 255]
    assert "SRGBColorSpace" in formats.FORMATS["three"].description


def test_css():
    text = formats.write(HEX_RAMPS["two-tone"], "css").decode()
    assert (
        "linear-gradient(to right,\n    #66667f 0%,\n    #66667f 37.5%,\n    #ffffff 37.5%," in text
    )
    assert "in oklab" in formats.write(PRESETS["gooch"], "css").decode()


def test_glsl_hlsl_h_tables():
    ramp = PRESETS["lander-default"]
    table = sample(ramp)
    glsl = formats.write(ramp, "glsl").decode()
    assert "const vec4 SHADE_TABLE[SHADE_TABLE_WIDTH] = vec4[SHADE_TABLE_WIDTH](" in glsl
    assert glsl.count("vec4(0.9, 0.9, 0.9, 1.0)") == 21
    hlsl = formats.write(ramp, "hlsl", symbol="toon").decode()
    assert "static const float4 TOON[32]" in hlsl and "float4 toon(float u)" in hlsl
    header = formats.write(ramp, "h").decode()
    assert "static const float shade_table[SHADE_TABLE_WIDTH] = {" in header
    grey = header.split("shade_table[SHADE_TABLE_WIDTH] = {")[1].split("}")[0]
    assert [float(v.rstrip("f")) for v in grey.replace(",", " ").split()] == LANDER_DEFAULT
    body = glsl.split("vec4[SHADE_TABLE_WIDTH](\n")[1].split("\n);")[0]
    values = [float(v) for row in re.findall(r"vec4\(([^)]*)\)", body) for v in row.split(",")]
    assert np.array_equal(np.float32(values).reshape(-1, 4), table)
    with pytest.raises(FormatError):
        formats.write(ramp, "glsl", symbol="bad name")


@pytest.mark.usefixtures("c_compiler")  # cc on PATH: skipped without it locally, fails in CI
def test_h_compiles(tmp_path):
    (tmp_path / "t.h").write_bytes(formats.write(PRESETS["gooch"], "h"))
    (tmp_path / "t.c").write_text(
        '#include "t.h"\nint main(void) { return '
        "shade_table_index(0.99f) == 31 && shade_table_index(-1.0f) == 0"
        " && shade_table_color(1.0f)[3] == 1.0f ? 0 : 1; }\n"
    )
    subprocess.run(
        ["cc", "-std=c99", "-Wall", "-Werror", "-o", str(tmp_path / "t"), str(tmp_path / "t.c")],
        check=True,
        capture_output=True,
    )
    subprocess.run([str(tmp_path / "t")], check=True)


# --- damaged input -------------------------------------------------------------------------


def _good(name):
    return formats.write(HEX_RAMPS["bands-alpha"], name)


@pytest.mark.parametrize("name", ["json", "png", "shd", "ggr", "tres"])
def test_empty_input(name):
    for data in (b"", b"   \n\n", b"\x00\x00\x00"):
        with pytest.raises(FormatError) as info:
            formats.read(data, name)
        assert type(info.value) is FormatError and info.value.field


@pytest.mark.parametrize("name", ["json", "png", "shd", "ggr", "tres"])
def test_truncated_input(name):
    data = _good(name)
    if name == "ggr":  # the trailer is a comment: cut into the segments
        data = data[: data.index(b"# shade-table")]
    if name == "shd":  # any whole number of lines is a table; one line is too few
        data = data + data
    cuts = {"shd": [4, 7]}.get(name, [len(data) // 3, len(data) // 2, len(data) - 16])
    for cut in cuts:
        with pytest.raises(FormatError):
            formats.read(data[:cut], name)


@pytest.mark.parametrize("name", ["json", "png", "shd", "ggr", "tres"])
def test_garbage_input(name):
    rng = np.random.default_rng(7)
    for n in (1, 17, 1000):
        with pytest.raises(FormatError):
            formats.read(rng.integers(0, 256, n, dtype=np.uint8).tobytes(), name)
    with pytest.raises(FormatError):
        formats.read(b"hello world\n", name)


@pytest.mark.parametrize(
    ("text", "where", "words"),
    [
        ("0.4\n0.4\nabc\n", "line 3", "one or two numbers"),
        ("0.4\n0.4 0.5 0.6\n", "line 2", "one or two numbers"),
        ("0.4\nnan\n", "line 2", "NaN"),
        ("0.4\ninf\n", "line 2", "NaN"),
        ("0.4\n1.5\n", "line 2", "[0, 1]"),
        ("0.4\n0.4 -1\n", "line 2", "[0, 1]"),
        ("0.4\n\n0.5\n", "line 2", "blank"),
        ("0.4\n", "file", "at least 2"),
    ],
)
def test_shd_errors_name_the_line(text, where, words):
    with pytest.raises(FormatError) as info:
        formats.read(text.encode(), "shd")
    assert info.value.field == where and words in info.value.message


def test_shd_limits():
    with pytest.raises(LimitError):
        formats.read(b"0.5\n" * 4097, "shd")
    ramp = formats.read(b"".join(b"%d\n" % (i // 16 % 2) for i in range(4096)), "shd")
    assert ramp.width == 4096 and len(ramp.stops) == 256
    with pytest.raises(LimitError):  # 4096 runs can't be 256 stops
        formats.read(b"".join(b"%d\n" % (i % 2) for i in range(600)), "shd")


def test_json_errors():
    with pytest.raises(FormatError) as info:
        formats.read(b'{"stops": [\n  {"position": 0,, }]}', "json")
    assert info.value.field.startswith("line 2")
    with pytest.raises(FormatError) as info:
        formats.read(b'{"stops": [{"position": NaN, "color": "#000000"}]}', "json")
    with pytest.raises(FormatError) as info:
        formats.read(b'{"stops": [{"position": 2, "color": "#000000"}]}', "json")
    assert info.value.field == "stops[0].position"
    with pytest.raises(FormatError):
        formats.read(b"[" * 100000 + b"]" * 100000, "json")
    with pytest.raises(LimitError):
        stops = [{"position": 0, "color": "#000000"}] * 300
        formats.read(json.dumps({"stops": stops}).encode(), "json")


def test_png_limits():
    def png(w, h):
        out = io.BytesIO()
        Image.new("RGBA", (w, h)).save(out, format="PNG")
        return out.getvalue()

    with pytest.raises(LimitError):
        formats.read(png(4097, 1), "png")
    with pytest.raises(FormatError):
        formats.read(png(1, 4), "png")
    out = io.BytesIO()
    Image.new("RGB", (8, 1)).save(out, format="JPEG")
    with pytest.raises(FormatError):
        formats.read(out.getvalue(), "png")
    # Any PNG mode reads: grey, palette, 16-bit grey.
    for mode in ("L", "P", "I;16", "LA", "RGB"):
        out = io.BytesIO()
        Image.new(mode, (4, 1)).save(out, format="PNG")
        assert formats.read(out.getvalue(), "png").width == 4


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (lambda t: t.replace("GIMP Gradient", "GIMP Palette"), "GIMP Gradient"),
        (lambda t: t.replace("\n2\n", "\nzwei\n"), "number of segments"),
        (lambda t: t.replace("\n2\n", "\n3\n"), "segment 3 of 3"),
        (lambda t: t.replace("\n2\n", "\n999\n"), "limit"),
        (lambda t: t.replace(" 5 0 0 0", " 9 0 0 0", 1), "blending type"),
        (lambda t: t.replace("0.5 0.75", "0.6 0.75", 1), "tile"),
        (lambda t: t.replace("0.0 0.25", "nan 0.25", 1), "NaN"),
        (lambda t: t.replace(" 5 0 0 0", " 5", 1), "fields"),
    ],
)
def test_ggr_errors(edit, words):
    ramp = hexramp([(0, "#000000"), (0.25, "#808080"), (0.75, "#ffffff")])
    text = edit(formats.write(ramp, "ggr").decode())
    error = LimitError if words == "limit" else FormatError
    with pytest.raises(error) as info:
        formats.read(text.encode(), "ggr")
    assert words in info.value.message and info.value.field


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda t: t.replace("[gd_resource", "[gd_scene"), "line 1"),
        (
            lambda t: t.replace("interpolation_mode = 1", "interpolation_mode = 7"),
            "interpolation_mode",
        ),
        (
            lambda t: t.replace("interpolation_mode = 1", "interpolation_mode = one"),
            "interpolation_mode",
        ),
        (lambda t: t.replace("PackedColorArray(0.4, ", "PackedColorArray("), "colors"),
        (lambda t: t.replace("PackedFloat32Array(0, ", "PackedFloat32Array(nan, "), "line 6"),
        (lambda t: t.replace('SubResource("', 'SubResource("x'), "line 11"),
        (lambda t: t.replace("width = 32", "width = 1"), "width"),
        (lambda t: t.replace("[resource]", "[nothing]"), "file"),
    ],
)
def test_tres_errors(edit, field):
    ramp = hexramp([(0, "#66667f"), (0.375, "#ffffff")])
    text = edit(formats.write(ramp, "tres").decode())
    with pytest.raises(FormatError) as info:
        formats.read(text.encode(), "tres")
    assert info.value.field == field


def test_tres_width_limit():
    text = formats.write(HEX_RAMPS["two-tone"], "tres").decode()
    with pytest.raises(LimitError) as info:
        formats.read(text.replace("width = 32", "width = 100000").encode(), "tres")
    assert info.value.field == "width"
