"""Every real mesh of the corpus renders, with its own colours; Lander's donut looks like his."""

import os
from pathlib import Path

import numpy as np
import pytest

from renderer.ramp.model import Ramp
from tests.conftest import corpus_files

pytestmark = pytest.mark.gl

TWO_TONE = Ramp.create([(0.0, (0.4, 0.4, 0.5)), (0.375, (1.0, 1.0, 1.0))])

# File -> (min, max) share of the frame covered by the object. multibody.stl is two small
# bodies far apart, so its bounding sphere is mostly empty.
COVERAGE = {"multibody.stl": (0.01, 0.5)}


def _object_mask(image):
    return (image[..., :3] != 255).any(-1)


def _files(corpus):
    return corpus_files(corpus / "ok", {".obj", ".glb", ".gltf", ".stl", ".ply", ".off"})


def test_every_ok_file_renders(corpus, render):
    from renderer.mesh import load

    files = _files(corpus)
    assert len(files) >= 10
    for path in files:
        mesh = load(path)
        res = render(mesh, TWO_TONE, size=[192, 192])  # camera up "auto": z for STL
        share = _object_mask(res.image).mean()
        lo, hi = COVERAGE.get(path.name, (0.05, 0.9))
        assert lo <= share <= hi, f"{path.name}: object covers {share:.1%} of the frame"


def _mean_color(corpus, render, name, **params):
    from renderer.mesh import load

    res = render(load(corpus / "ok" / name), TWO_TONE, size=[192, 192], **params)
    mask = _object_mask(res.image)
    lit = mask & (res.image[..., :3].astype(int).sum(-1) > 120)  # skip lines and dark band
    return res.image[lit][:, :3].astype(float).mean(0)


def test_duck_is_yellow(corpus, render):
    r, g, b = _mean_color(corpus, render, "Duck.glb")
    assert r > 150 and g > 120 and b < 0.6 * g


def test_vertex_colours_show(corpus, render):
    from renderer.mesh import load

    res = render(load(corpus / "ok" / "cube_with_vertexcolors.obj"), TWO_TONE, size=[192, 192])
    px = res.image[_object_mask(res.image)][:, :3].astype(int)
    # Many distinct hues, not a grey cube.
    assert (px.max(1) - px.min(1)).mean() > 40
    assert len(np.unique(px // 32, axis=0)) > 20


def test_texture_shows(corpus, render):
    r, g, b = _mean_color(corpus, render, "BoxTextured.glb")
    assert not (abs(r - g) < 10 and abs(g - b) < 10), "texture colours, not grey"


def test_base_color_override_wins_over_texture(corpus, render):
    r, g, b = _mean_color(corpus, render, "BoxTextured.glb", base_color="#ff0000")
    assert r > 200 and g < 30 and b < 30


def load_shd(path):
    """Lander's .shd: one grey value per line (optionally a second, alpha) -> (W, 4) table."""
    rows = []
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        grey = float(parts[0])
        alpha = float(parts[1]) if len(parts) > 1 else 1.0
        rows.append([grey, grey, grey, alpha])
    return np.array(rows, np.float32)


def test_lander_donut_is_two_tone_purple_with_black_silhouettes(corpus, render):
    from PIL import Image

    from renderer.mesh import load
    from renderer.ramp.color import linear_to_srgb, srgb_to_linear

    table = load_shd(corpus / "lander" / "oneshad.shd")
    assert table.shape == (32, 4)
    mesh = load(corpus / "lander" / "Donut.obj")
    res = render(mesh, table, size=[512, 512], camera={"yaw": 0, "pitch": 35})
    if os.environ.get("SHADE_TABLE_SCREENSHOTS"):  # docs/images/donut.png, on request only
        Image.fromarray(res.image).save(Path(os.environ["SHADE_TABLE_SCREENSHOTS"]) / "donut.png")
    kd = np.array([0.7, 0.0, 0.7])  # Donut.mtl Kd, sRGB
    want = [
        np.round(linear_to_srgb(srgb_to_linear(np.array([g] * 3)) * srgb_to_linear(kd)) * 255)
        for g in (0.4, 1.0)
    ]
    px = res.image[..., :3].reshape(-1, 3).astype(int)
    counts = {}
    for i, w in enumerate(want):
        counts[i] = int((np.abs(px - w).max(1) <= 1).sum())
    assert counts[0] > 5000 and counts[1] > 5000, counts  # both tones, large areas
    black = int((px.max(1) < 40).sum())
    assert black > 1000, "black silhouettes"
    assert (px[:, 1] <= px[:, 0]).mean() > 0.99, "purple: no green anywhere"
