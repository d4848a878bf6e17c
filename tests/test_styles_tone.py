"""The styles keep the ramp's tone (issue 21): on the four-band sphere, each band's mean
darkness is its texel's, for hatching, halftone and every built-in textured pattern.

Darkness is the ramp texel's own measure of ink (styles.glsl ``ink_amount``): 1 − the sRGB
encoding of its linear luminance, the grey an artist sees. The same measure of each output
pixel, averaged over a band, is what the band looks like from a step back, so the target and
the measurement agree: a cel render of the ramp measures exactly its texels' darkness.

``python -m tests.test_styles_tone [DIR]`` prints the per-band figures (and saves the
renders in DIR): the issue's "before and after" numbers come from it.
"""

import numpy as np
import pytest

from renderer.mesh import builtins
from renderer.ramp.color import linear_to_srgb, srgb_to_linear
from renderer.ramp.model import Ramp
from renderer.render import styles, tam
from renderer.render.params import RenderParams
from tests.test_styles import bands, sphere_body

pytestmark = pytest.mark.gl

#: the issue's four bands, dark to light: darkness 0.81, 0.56, 0.31, 0
HEXES = ("#303030", "#707070", "#b0b0b0", "#ffffff")
GREYS = tuple(int(h[1:3], 16) / 255 for h in HEXES)
TOLERANCE = 0.05


def grey_ramp() -> Ramp:
    return Ramp.create([(k / 4, (g, g, g)) for k, g in enumerate(GREYS)], "constant")


def alpha_ramp() -> Ramp:
    """The textured style's tone is its alpha (the shadow's share): white, alpha the grey."""
    return Ramp.create([(k / 4, (1.0, 1.0, 1.0, g)) for k, g in enumerate(GREYS)], "constant")


def darkness(rgb8: np.ndarray) -> np.ndarray:
    """1 − the sRGB grey of each pixel's linear luminance (ink_amount's measure)."""
    lum = srgb_to_linear(rgb8[..., :3] / 255.0) @ np.array([0.2126, 0.7152, 0.0722])
    return 1.0 - linear_to_srgb(np.clip(lum, 0.0, 1.0))


def texel_darkness(table: np.ndarray) -> np.ndarray:
    lum = srgb_to_linear(table[:, :3].astype(np.float64)) @ np.array([0.2126, 0.7152, 0.0722])
    return 1.0 - linear_to_srgb(np.clip(lum, 0.0, 1.0))


#: (name, style, ramp, each band's target darkness from its texel)
def cases():
    four = texel_darkness(np.array([(g, g, g, 1.0) for g in GREYS]))
    shadow = 1.0 - np.array(GREYS)
    out = [
        ("cel", "cel", grey_ramp, four),
        ("hatching", {"kind": "hatching"}, grey_ramp, four),
        (
            "hatching 9 tones, spacing 6",
            {"kind": "hatching", "tones": 9, "spacing": 6},
            grey_ramp,
            four,
        ),
        ("halftone", {"kind": "halftone"}, grey_ramp, four),
    ]
    for pattern in styles.PATTERNS:
        # at shadow s the pattern inks s of its full coverage (the texel's darkness there)
        full = styles.pattern_coverage(pattern, 6.0)
        style = {"kind": "textured", "pattern": pattern}
        out.append((f"textured {pattern}", style, alpha_ramp, shadow * full))
    # Supersampled, the patterns are drawn once an output pixel (the box filter in linear
    # light would lighten their edges); at half resolution, once a drawn pixel.
    crosshatch = shadow * styles.pattern_coverage("crosshatch", 6.0)
    for label, extra in (("supersample 3", SUPERSAMPLED), ("resolution ½", {"resolution": 0.5})):
        out += [
            (f"hatching, {label}", {"kind": "hatching"}, grey_ramp, four, extra),
            (f"halftone, {label}", {"kind": "halftone"}, grey_ramp, four, extra),
            (
                f"textured crosshatch, {label}",
                {"kind": "textured", "pattern": "crosshatch"},
                alpha_ramp,
                crosshatch,
                extra,
            ),
        ]
    # texture space (mipmapped in UV) without multisampling: its shader compiles for a
    # plain sampler2D G-buffer too
    texture = {"kind": "hatching", "space": "texture", "scale": 3}
    out.append(("hatching in texture space, MSAA 1", texture, grey_ramp, four, {"antialias": 1}))
    return [c if len(c) == 5 else (*c, {}) for c in out]


SUPERSAMPLED = {"antialias": {"msaa": 1, "supersample": 3}}


def band_means(render_fn, mesh, style, ramp, extra=None) -> tuple[list[float], np.ndarray]:
    res = render_fn(mesh, ramp, **sphere_body(style, **(extra or {})))
    # the bands of the image as drawn (half the size at resolution ½)
    k = bands(sphere_body(style, size=res.image.shape[0]), mesh)
    d = darkness(res.image)
    return [float(d[k == b].mean()) for b in range(4)], res.image


@pytest.fixture(scope="module")
def sphere():
    return builtins.sphere(256, 128)


@pytest.mark.parametrize("case", range(len(cases())), ids=[c[0] for c in cases()])
def test_each_band_keeps_its_texels_darkness(render, sphere, case):
    name, style, ramp, want, extra = cases()[case]
    got, _ = band_means(render, sphere, style, ramp(), extra)
    for b in range(4):
        assert abs(got[b] - want[b]) < TOLERANCE, (
            f"{name}, band {b}: mean darkness {got[b]:.3f}, its texel's {want[b]:.3f}"
        )


def test_hatching_strokes_are_dark_at_their_centre(render, sphere):
    # Each hatched band's strokes reach full ink, thin ones too (the darkest hatching
    # pixel had luminance 79). Only the strokes of the tone being blended in are lighter: at
    # the blend's share, which is what keeps the band's mean.
    body = sphere_body({"kind": "hatching", "stroke_width": 1.0, "angle": 0})
    image = render(sphere, grey_ramp(), **body).image
    k, d = bands(body, sphere), darkness(image)
    for b in range(3):
        assert d[k == b].max() > 0.99, f"band {b}: darkest pixel {d[k == b].max():.3f}"


@pytest.mark.parametrize(
    "tones, width, spacing, cross_from",
    [(6, 1.5, 4.0, 4), (2, 1.5, 4.0, None), (9, 0.5, 12.0, 1), (4, 3.0, 5.0, 2), (9, 1.5, 1.0, 9)],
)
def test_each_tone_reaches_its_target(tones, width, spacing, cross_from):
    m = tam.generate(tones, 256, width, spacing, cross_from, seed=3)
    # Strokes are added until the tone is reached: over it by at most one stroke segment
    # (a stroke width across the whole map, 3 texels of 256 at the most here).
    over = m.coverage - m.target
    assert (over >= -1e-9).all() and (over < 3 * 256 / 256**2 + 1e-9).all(), over
    assert m.coverage[-1] == 1.0, "the darkest tone is the ramp's black"
    # every stroke has a row of full ink at its centre: a row inked at all is one, or is a
    # stroke's side next to one
    ink = m.tones[0].max(axis=1)
    centre = np.maximum.reduce([np.roll(ink, k) for k in range(-int(width), int(width) + 1)])
    assert (centre[ink > 0] == 1.0).all()


def figures(out_dir=None) -> list[tuple[str, list[float], list[float]]]:
    """(name, measured, target) per case, rendered in a context of its own."""
    from PIL import Image

    from renderer.gl.context import create_context
    from renderer.gl.pipeline import CelRenderer

    ctx = create_context()
    ctx.__enter__()
    renderer = CelRenderer(ctx)
    mesh = builtins.sphere(256, 128)

    def render_fn(mesh, ramp, **body):
        return renderer.render(mesh, None, ramp.sample(), RenderParams.from_dict(body))

    rows = []
    for name, style, ramp, want, extra in cases():
        got, image = band_means(render_fn, mesh, style, ramp(), extra)
        if out_dir:
            Image.fromarray(image).save(f"{out_dir}/{name.replace(' ', '-')}.png")
        rows.append((name, [round(v, 3) for v in got], [round(float(v), 3) for v in want]))
    renderer.release()
    return rows


if __name__ == "__main__":
    import sys

    for name, got, want in figures(sys.argv[1] if len(sys.argv) > 1 else None):
        print(f"{name:30s} measured {got}  texel {want}")


# --- the README's pictures ---------------------------------------------------------------------

#: the README's style strip: (label, style, ramp) on suzanne; textured reads the alpha ramp
STRIP = (
    ("cel", "cel", grey_ramp),
    ("halftone", {"kind": "halftone"}, grey_ramp),
    ("hatching", {"kind": "hatching"}, grey_ramp),
    ("textured", {"kind": "textured", "pattern": "hatch"}, alpha_ramp),
    ("matcap", "matcap", grey_ramp),
)


def test_readme_pictures(render, sphere, corpus, tmp_path):
    """docs/images/styles-suzanne.png (the five styles on suzanne, the four-band ramp) and
    hatching-after.png (the four-band sphere, default hatching; hatching-before.png is the
    same render before issue 21). Written to SHADE_TABLE_SCREENSHOTS=DIR when set."""
    import os
    from pathlib import Path

    from PIL import Image, ImageDraw

    from renderer.mesh import load

    out = Path(os.environ.get("SHADE_TABLE_SCREENSHOTS") or tmp_path)
    out.mkdir(parents=True, exist_ok=True)
    path = corpus / "ok" / "suzanne.obj"
    mesh = load(path.read_bytes(), path.name)
    side, label = 300, 30
    strip = Image.new("RGB", (side * len(STRIP), side + label), "white")
    draw = ImageDraw.Draw(strip)
    panels = []
    for i, (name, style, ramp) in enumerate(STRIP):
        body = {"size": [side, side], "background": "#ffffff", "style": style}
        image = render(mesh, ramp(), **body).image
        panels.append(darkness(image))
        strip.paste(Image.fromarray(image[..., :3]), (i * side, 0))
        width = draw.textlength(name)
        draw.text((i * side + (side - width) / 2, side + 8), name, fill="black")
    strip.save(out / "styles-suzanne.png")
    # every style shows suzanne, each its own way, and the hatching is as dark as cel's bands
    cel = panels[0]
    assert all(not np.array_equal(cel, d) for d in panels[1:4])
    assert abs(float(panels[2].mean()) - float(cel.mean())) < 0.05
    _, image = band_means(render, sphere, {"kind": "hatching"}, grey_ramp())
    Image.fromarray(image[..., :3]).save(out / "hatching-after.png")
