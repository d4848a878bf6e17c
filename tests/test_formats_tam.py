"""``format=tam``: the hatching style's tonal art map as a PNG atlas, a JSON index and a GLSL
lookup. The atlas's tones are renderer/render/tam.py's arrays (to 8 bits), the JSON's coverage is
the ink measured on the PNG, and the ramp's texels land on the tones the hatching style picks."""

import io
import json
import zipfile

import numpy as np
import pytest
from PIL import Image

from renderer import formats
from renderer.errors import FormatError, LimitError
from renderer.formats.base import file_stem, grey
from renderer.ramp.model import sample
from renderer.ramp.presets import PRESETS
from renderer.render import tam
from tests.conftest import skip_or_fail

RAMP = PRESETS["lander-default"]


def unpack(data: bytes) -> tuple[np.ndarray, dict, str]:
    z = zipfile.ZipFile(io.BytesIO(data))
    names = z.namelist()
    stem = file_stem(RAMP.name)
    assert sorted(names) == sorted(f"{stem}.tam.{e}" for e in ("png", "json", "glsl")), names
    image = np.asarray(Image.open(io.BytesIO(z.read(f"{stem}.tam.png"))).convert("L"))
    return image, json.loads(z.read(f"{stem}.tam.json")), z.read(f"{stem}.tam.glsl").decode()


@pytest.mark.parametrize(
    "options",
    [{}, {"tones": "4", "seed": "7", "size": "64", "cross_from": "none", "spacing": "6"}],
    ids=["defaults", "options"],
)
def test_atlas_tones_are_tam_arrays_and_coverage_is_measured(options):
    image, index, code = unpack(formats.write(RAMP, "tam", **options))
    expected = tam.generate(
        int(options.get("tones", 6)),
        int(options.get("size", 256)),
        1.5,
        float(options.get("spacing", 4.0)),
        None if "cross_from" in options else 4,
        int(options.get("seed", 1)),
    )
    n, size = len(expected.tones), expected.size
    assert image.shape == (size, n * size)
    assert index["tones"] == n and index["size"] == size
    assert [o["tone"] for o in index["order"]] == list(range(1, n + 1))
    for o, tone in zip(index["order"], expected.tones, strict=True):
        tile = image[:, o["x"] : o["x"] + size].astype(np.float64)
        ink = 1.0 - tile / 255.0
        # the tile is tam.py's array, to 8 bits
        assert np.abs(ink - tone).max() <= 0.5 / 255 + 1e-9
        # the JSON's coverage is tam.py's mean ink, and the ink measured on the PNG
        assert o["coverage"] == pytest.approx(float(tone.mean()), abs=1e-9)
        assert o["coverage"] == pytest.approx(ink.mean(), abs=0.5 / 255)
        # made to the ramp's tone: tone t of N to a mean ink of t / N
        assert o["target"] == pytest.approx(o["tone"] / n)
        assert abs(o["coverage"] - o["target"]) < 0.01
    coverage = [o["coverage"] for o in index["order"]]
    assert coverage == sorted(coverage) and coverage[0] > 0  # lightest first
    assert f"const int TAM_TONES = {n};" in code and "float tam_hatch(float ink" in code


def test_ramp_texels_as_tone_positions():
    _, index, _ = unpack(formats.write(RAMP, "tam"))
    ink = 1.0 - grey(sample(RAMP))
    assert index["ramp"]["ink"] == pytest.approx(ink.tolist(), abs=1e-6)
    assert index["ramp"]["tone_position"] == pytest.approx((ink * 6).tolist(), abs=1e-5)


def test_bad_options_name_the_option():
    with pytest.raises(LimitError) as e:  # over a maximum is a limit (413)
        formats.write(RAMP, "tam", tones="12")
    assert e.value.field == "tones" and "between 2 and 9" in e.value.message
    with pytest.raises(FormatError) as e:
        formats.write(RAMP, "tam", spacing="wide")
    assert e.value.field == "spacing" and "must be a number" in e.value.message


@pytest.fixture(scope="module")
def client(live_server):
    if not live_server.url:
        skip_or_fail("no server")
    with live_server.client() as c:
        yield c


def test_export_over_http(client):
    r = client.post("api/ramps/export?format=tam&tones=3", json=RAMP.to_dict())
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/zip"
    image, index, _ = unpack(r.content)
    assert index["tones"] == 3 and image.shape == (256, 3 * 256)
