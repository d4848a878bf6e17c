"""Ramp file formats: the ``mapping`` writer option and naming imports from their file names."""

import io
import re
import struct
import zlib

import numpy as np
import pytest
from PIL import Image

from renderer import formats
from renderer.errors import FormatError, UnsupportedFormatError
from renderer.ramp.color import parse_hex
from renderer.ramp.model import Ramp, Stop, sample
from renderer.ramp.presets import PRESETS

DARK = parse_hex("#66667f")
LIGHT = parse_hex("#ffffff")
TWO_TONE = PRESETS["lander-two-tone"]  # ε = 0.375, W = 32
# Half-Lambert texel i shows the clamped ramp at max(2(i + 0.5)/32 − 1, 0) = max((2i − 31)/32, 0),
# which reaches 0.375 = 12/32 when 2i − 31 >= 12, i.e. from i = 22 on.
HALF_LAMBERT_DARK = 22

TEXEL_FORMATS = ["png", "png16", "bin", "npy", "shd", "glsl", "hlsl", "h"]


def _png_rows(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))


def _png16_rows(data: bytes) -> np.ndarray:
    """The 16-bit strip the png16 writer assembles (filter 0 rows), decoded by hand."""
    assert data[12:16] == b"IHDR"
    w, h = struct.unpack(">II", data[16:24])
    idat = data.index(b"IDAT")
    size = struct.unpack(">I", data[idat - 4 : idat])[0]
    raw = zlib.decompress(data[idat + 4 : idat + 4 + size])
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(h, 1 + w * 8)
    assert np.all(rows[:, 0] == 0)
    return rows[:, 1:].copy().view(">u2").reshape(h, w, 4)


def _code_floats(text: str, kind: str) -> np.ndarray:
    rows = re.findall(kind + r"\(([^)]*)\)", text)
    return np.array([[float(v) for v in r.split(",")] for r in rows], dtype=np.float32)


def _written_table(ramp: Ramp, name: str, **options) -> np.ndarray:
    """(W, 4) float table read back from a file as each format writes it."""
    data = formats.write(ramp, name, **options)
    if name == "png":
        return _png_rows(data)[0] / 255.0
    if name == "png16":
        return _png16_rows(data)[0] / 65535.0
    if name == "bin":
        return np.frombuffer(data, dtype="<f4").reshape(-1, 4)
    if name == "npy":
        return np.load(io.BytesIO(data))
    if name == "shd":
        grey = np.array([float(line) for line in data.decode().split()])
        return np.stack([grey, grey, grey, np.ones_like(grey)], axis=1)
    text = data.decode()
    if name == "glsl":
        return _code_floats(text, "vec4")
    if name == "hlsl":
        return _code_floats(text, "float4")
    rgba = text.split("_rgba[SHADE_TABLE_WIDTH][4] = {", 1)[1].split("};", 1)[0]
    return np.array(
        [
            [float(v.rstrip("f")) for v in row.split(",")]
            for row in re.findall(r"\{([^{}]*)\}", rgba)
        ],
        dtype=np.float32,
    )


def test_reference_texels_by_hand():
    """The half-Lambert table of Lander's two-tone, computed texel by texel."""
    for i in range(32):
        u = max(2 * (i + 0.5) / 32 - 1, 0.0)
        assert (u >= 0.375) == (i >= HALF_LAMBERT_DARK)
    table = sample(TWO_TONE, mapping="half_lambert")
    assert np.array_equal(table[:HALF_LAMBERT_DARK], np.tile(np.float32(DARK), (22, 1)))
    assert np.array_equal(table[HALF_LAMBERT_DARK:], np.tile(np.float32(LIGHT), (10, 1)))


@pytest.mark.parametrize("name", TEXEL_FORMATS)
def test_every_texel_writer_takes_mapping(name):
    assert "mapping" in formats.FORMATS[name].options
    assert formats.FORMATS[name].options["mapping"] == formats.FORMATS["png"].options["mapping"]


@pytest.mark.parametrize("name", TEXEL_FORMATS)
@pytest.mark.parametrize("mapping", ["half_lambert", "clamped"])
def test_two_tone_texels(name, mapping):
    """Dark texels 0–21 and light 22–31 for half-Lambert; 0–11 and 12–31 for clamped
    (docs/DESIGN.md §2). shd holds the grey: the dark colour's luminance."""
    table = _written_table(TWO_TONE, name, mapping=mapping)
    assert table.shape == (32, 4)
    edge = HALF_LAMBERT_DARK if mapping == "half_lambert" else 12
    dark, light = table[0], table[-1]
    assert np.all(table[:edge] == dark) and np.all(table[edge:] == light)
    assert not np.array_equal(dark, light)
    quantum = {"png": 255, "png16": 65535}.get(name)
    expected = sample(TWO_TONE, mapping=mapping)
    if name == "shd":
        assert np.allclose(dark[:3], formats.base.grey(expected[:1])[0], atol=5e-3)
        assert np.all(light == 1.0)
    elif quantum:
        assert np.array_equal(np.round(table * quantum), np.round(expected * quantum))
    else:
        assert np.array_equal(table.astype(np.float32), expected)


def test_default_is_clamped_and_strings_are_accepted():
    for name in TEXEL_FORMATS:
        assert formats.write(TWO_TONE, name) == formats.write(TWO_TONE, name, mapping="clamped")
    # Query strings give strings: width, channels, mapping all together.
    data = formats.write(
        TWO_TONE, "bin", width="64", channels="3", mapping="half_lambert", encoding="linear"
    )
    got = np.frombuffer(data, dtype="<f4").reshape(64, 3)
    want = sample(TWO_TONE, 64, mapping="half_lambert", encoding="linear")[:, :3]
    assert np.array_equal(got, want)
    # u' = (2i + 1)/64 − 1 >= 0.375  <=>  i >= 43.5
    assert np.all(got[:44] == got[0]) and np.all(got[44:] == got[-1])


@pytest.mark.parametrize("name", [*TEXEL_FORMATS, "css"])
def test_bad_mapping_names_the_option(name):
    with pytest.raises(FormatError) as info:
        formats.write(TWO_TONE, name, mapping="lambert")
    assert info.value.field == "mapping" and "half_lambert" in info.value.message


def test_half_lambert_smooth_ramp_texels():
    ramp = PRESETS["soft-two-tone"].with_width(64)
    u = np.maximum(2 * (np.arange(64) + 0.5) / 64 - 1, 0)
    from renderer.ramp.model import evaluate

    want = evaluate(ramp, u).astype(np.float32)
    got = np.load(io.BytesIO(formats.write(ramp, "npy", mapping="half_lambert")))
    assert np.array_equal(got, want)
    assert np.array_equal(
        _png16_rows(formats.write(ramp, "png16", mapping="half_lambert"))[0],
        np.round(want.astype(np.float64) * 65535),
    )


def test_png_half_lambert_round_trip():
    """A half-Lambert strip reads back as the resampled ramp, exact at its width."""
    back = formats.read(formats.write(TWO_TONE, "png", mapping="half_lambert", height=4), "png")
    assert back.interpolation == "constant"
    assert [s.position for s in back.stops] == [0.0, HALF_LAMBERT_DARK / 32]
    assert np.array_equal(
        np.round(sample(back) * 255), np.round(sample(TWO_TONE, mapping="half_lambert") * 255)
    )


def test_shd_half_lambert_numbers():
    lines = formats.write(PRESETS["lander-default"], "shd", mapping="half_lambert").split()
    # default.shd: 0.4 below u = 8/32, 0.9 to 29/32, 1.0 above. Half-Lambert texel i shows
    # u = (2i − 31)/32: 0.4 for i < 19.5, 0.9 for i < 30, 1.0 for i = 30, 31.
    assert lines == [b"0.4"] * 20 + [b"0.9"] * 10 + [b"1.0"] * 2


def test_css_half_lambert():
    def stops(ramp, **options):
        text = formats.write(ramp, "css", **options).decode()
        body = text.split("linear-gradient(", 1)[1].split(");", 1)[0]
        return [p.strip() for p in body.split(",")[1:]]

    assert stops(TWO_TONE) == ["#66667f 0%", "#66667f 37.5%", "#ffffff 37.5%", "#ffffff 100%"]
    assert stops(TWO_TONE, mapping="half_lambert") == [
        "#66667f 0%",
        "#66667f 68.75%",
        "#ffffff 68.75%",
        "#ffffff 100%",
    ]
    gooch = PRESETS["gooch"]
    assert stops(gooch, mapping="half_lambert") == ["#4040cc 0%", "#4040cc 50%", "#cccc40 100%"]
    hard = Ramp.create([Stop(0, DARK), Stop(0, LIGHT), Stop(1, DARK)], "linear")
    assert stops(hard, mapping="half_lambert") == [
        "#ffffff 0%",
        "#ffffff 50%",
        "#66667f 50%",
        "#ffffff 50%",
        "#66667f 100%",
    ]
    assert "half-Lambert" in formats.write(gooch, "css", mapping="half_lambert").decode()


def test_code_header_states_mapping():
    text = formats.write(TWO_TONE, "glsl", mapping="half_lambert").decode()
    assert "u = 0.5·N·L + 0.5" in text
    assert "u = max(N·L, 0)" in formats.write(TWO_TONE, "h").decode()


# --- names from file names -----------------------------------------------------------------

ONESHAD = ("0.4\n" * 14 + "1.0\n" * 18).encode()


def test_read_names_an_unnamed_file_after_its_stem():
    ramp = formats.read(ONESHAD, "shd", filename="oneshad.shd")
    assert ramp.name == "oneshad"
    assert np.array_equal(sample(ramp)[:, 0], np.float32([0.4] * 14 + [1.0] * 18))
    # the old call still works and leaves the name empty
    assert formats.read(ONESHAD, "shd").name == ""
    # the format may come from the file name alone; paths and Windows paths give the stem
    assert formats.read(ONESHAD, filename="lander/default.shd").name == "default"
    assert formats.read(ONESHAD, filename=r"C:\ramps\Warm Cel.shd").name == "Warm Cel"
    # the format's whole ending goes, and the given format wins over the file name's
    unnamed = Ramp.create(TWO_TONE.stops)
    png = formats.write(unnamed, "png")
    assert formats.read(png, filename="toon.png").name == "toon"
    assert formats.read(png, "png", filename="toon.three.png").name == "toon"


def test_a_name_in_the_file_wins():
    assert (
        formats.read(formats.write(TWO_TONE, "png"), "png", filename="x.png").name
        == "Lander two-tone"
    )
    for name in ("json", "ggr", "tres"):
        assert (
            formats.read(formats.write(TWO_TONE, name), name, filename=f"x.{name}").name
            == "Lander two-tone"
        )
        unnamed = Ramp.create(TWO_TONE.stops, width=32)
        assert (
            formats.read(formats.write(unnamed, name), name, filename=f"dir/x.{name}").name == "x"
        )


def test_png_title_names_the_ramp():
    assert formats.read(formats.write(TWO_TONE, "png"), "png").name == "Lander two-tone"


def test_read_without_format_or_filename():
    with pytest.raises(UnsupportedFormatError):
        formats.read(ONESHAD)
    with pytest.raises(UnsupportedFormatError):
        formats.read(ONESHAD, filename="ramp.tga")


def test_long_file_names_are_cut_to_the_name_limit():
    ramp = formats.read(ONESHAD, filename="a" * 300 + ".shd")
    assert ramp.name == "a" * 200
    assert Ramp.create(ramp.stops, name=ramp.name).name == ramp.name
    assert formats.read(ONESHAD, filename=".shd").name == ""
    assert [Stop(s.position, s.color) for s in ramp.stops] == list(ramp.stops)
