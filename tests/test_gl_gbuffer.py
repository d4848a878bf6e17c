"""The ramp-only fast path: a request that changes only the shade table re-runs the composite
pass over the cached G-buffer, draws no geometry, and gives the image a full render gives."""

import numpy as np
import pytest

from renderer.mesh import builtins
from renderer.ramp.model import Ramp
from renderer.render.params import RenderParams

pytestmark = pytest.mark.gl

A = Ramp.create([(0.0, (0.25, 0.25, 0.35)), (0.375, (1.0, 1.0, 1.0))])
B = Ramp.create([(0.0, (0.5, 0.1, 0.1)), (0.3, (0.9, 0.5, 0.2)), (0.7, (1.0, 0.95, 0.7))], width=64)
SMOOTH = Ramp.from_dict(
    {
        "stops": [{"position": 0.0, "color": "#1b2a4a"}, {"position": 1.0, "color": "#ffffff"}],
        "interpolation": "smooth",
        "width": 16,
    }
)

SCENES = {
    "defaults_msaa4_lines": ("torus", {}),
    "msaa_off": ("knot", {"antialias": 1}),
    "supersample2_msaa": (
        "two_material",
        {
            "antialias": {"msaa": 4, "supersample": 2},
            "outline": {
                "material": {"width": 2, "color": "#00ff00"},
                "crease": {"width": 1.5, "color": "#202020"},
            },
        },
    ),
    "transparent_ortho": (
        "cube",
        {"background": "transparent", "camera": {"projection": "orthographic", "yaw": 20}},
    ),
    "vertex_half_lambert": ("sphere", {"shading": "vertex", "mapping": "half_lambert"}),
    "soften": ("knot", {"soften": 1.5}),
    "specular_rim": (
        "torus",
        {
            "base_color": "#ffd27f",
            "light": {"color": "#ffe0c0"},
            "specular": {"threshold": 0.9},
            "rim": {"color": "#404080", "width": 0.3, "lit_only": False},
        },
    ),
    "hull_boundary": (
        "capsule",
        {"outline": {"silhouette": {"method": "hull", "width": 3}, "boundary": {"width": 2}}},
    ),
    "backface_no_msaa": (
        "knot",
        {
            "antialias": 1,
            "outline": {"silhouette": {"method": "backface", "width": 2, "color": "#ff0000"}},
        },
    ),
}


def _table(r):
    return r.sample()


def _assert_same(a, b, levels=1):
    diff = np.abs(a.astype(int) - b.astype(int)).max()
    assert diff <= levels, f"fast path differs from a full render by {diff} levels"


@pytest.mark.parametrize("name", sorted(SCENES))
def test_ramp_only_change_equals_a_full_render(renderer, name):
    mesh_name, body = SCENES[name]
    mesh = builtins.builtin(mesh_name)
    params = RenderParams.from_dict({"size": [160, 128]} | body)
    key = f"gbuffer-test/{mesh_name}"
    first = renderer.render(mesh, key, _table(A), params)
    passes = renderer.geometry_passes
    for ramp in (B, SMOOTH):
        fast = renderer.render(mesh, key, _table(ramp), params)
        assert fast.info["gbuffer_hit"] is True
        assert renderer.geometry_passes == passes, "no geometry drawn"
        assert fast.timings.geometry_ms == 0.0 and fast.timings.composite_ms > 0.0
        renderer.gbuffers.clear()  # a fresh, full render with the same ramp
        full = renderer.render(mesh, key, _table(ramp), params)
        assert full.info["gbuffer_hit"] is False and full.timings.geometry_ms > 0.0
        passes = renderer.geometry_passes
        _assert_same(fast.image, full.image)
        assert not np.array_equal(fast.image, first.image), "the ramp did change the picture"
    # And back to the first ramp: the first image again.
    again = renderer.render(mesh, key, _table(A), params)
    assert again.info["gbuffer_hit"]
    _assert_same(again.image, first.image)


def test_textured_and_vertex_coloured_meshes_take_the_fast_path(renderer, corpus):
    from renderer.mesh import load

    for name in ("Duck.glb", "cube_with_vertexcolors.obj"):
        mesh = load(corpus / "ok" / name)
        params = RenderParams.from_dict({"size": [128, 128]})
        renderer.render(mesh, name, _table(A), params)
        fast = renderer.render(mesh, name, _table(B), params)
        assert fast.info["gbuffer_hit"]
        renderer.gbuffers.clear()
        full = renderer.render(mesh, name, _table(B), params)
        assert not full.info["gbuffer_hit"]
        _assert_same(fast.image, full.image)


CHANGES = {
    "camera": {"camera": {"yaw": 31}},
    "zoom": {"camera": {"zoom": 1.1}},
    "light": {"light": {"direction": [0.1, 0.5, 0.8]}},
    "size": {"size": [100, 96]},
    "outline": {"outline": {"silhouette": {"width": 3}}},
    "crease_angle": {"outline": {"crease": {"angle": 20}}},
    "shading": {"shading": "vertex"},
    "mapping": {"mapping": "half_lambert"},
    "base_color": {"base_color": "#ff8040"},
    "antialias": {"antialias": 1},
    "supersample": {"antialias": {"supersample": 2}},
    "quality": {"quality": "draft"},
    "specular": {"specular": {"threshold": 0.9}},
    "rim": {"rim": {"width": 0.3}},
    "world_light": {"light": {"space": "world"}},
    "boundary": {"outline": {"boundary": True}},
}
#: what only the composite reads: these reuse the G-buffer (the specular and rim bands are on
#: in the base for their colour changes to show)
COMPOSITE_CHANGES = {
    "background": {"background": "#203040"},
    "transparent": {"background": "transparent"},
    "soften": {"soften": 1.0},
    "light_color": {"light": {"color": "#ffd0a0"}},
    "line_color": {
        "outline": {"silhouette": {"color": "#ff0000"}, "material": {"color": "#00ff00"}}
    },
    "specular_color": {"specular": {"color": "#ff00ff"}},
    "rim_color": {"rim": {"color": "#00ffff"}},
}
BANDS_ON = {"specular": True, "rim": True}


def _render_after_base(renderer, base, change):
    mesh = builtins.torus()
    renderer.render(mesh, "gbuffer-test/torus", _table(A), RenderParams.from_dict(base))
    hit = renderer.render(mesh, "gbuffer-test/torus", _table(B), RenderParams.from_dict(base))
    assert hit.info["gbuffer_hit"]
    passes = renderer.geometry_passes
    changed = {**base, **change}
    for part in ("light", "outline", "specular", "rim"):
        if isinstance(base.get(part), dict) and part in change:
            changed[part] = {**base[part], **change[part]}
    other = RenderParams.from_dict(changed)
    return mesh, other, renderer.render(mesh, "gbuffer-test/torus", _table(B), other), passes


@pytest.mark.parametrize("change", sorted(CHANGES))
def test_any_other_change_redraws_the_geometry(renderer, change):
    mesh, other, res, passes = _render_after_base(renderer, {"size": [96, 96]}, CHANGES[change])
    assert res.info["gbuffer_hit"] is False and res.timings.geometry_ms > 0.0
    assert renderer.geometry_passes == passes + 1
    # ... and it is right: the same as a render with an empty G-buffer cache.
    renderer.gbuffers.clear()
    _assert_same(res.image, renderer.render(mesh, "gbuffer-test/torus", _table(B), other).image)


@pytest.mark.parametrize("change", sorted(COMPOSITE_CHANGES))
def test_a_colour_soften_or_background_change_runs_only_the_composite(renderer, change):
    base = {"size": [96, 96], **BANDS_ON}
    mesh, other, res, passes = _render_after_base(renderer, base, COMPOSITE_CHANGES[change])
    assert res.info["gbuffer_hit"] is True and res.timings.geometry_ms == 0.0
    assert renderer.geometry_passes == passes
    # ... and the picture changed, and is the one a cold cache draws.
    before = renderer.render(
        mesh, "gbuffer-test/torus", _table(B), RenderParams.from_dict(base)
    ).image
    assert np.abs(res.image.astype(int) - before.astype(int)).max() > 8
    renderer.gbuffers.clear()
    _assert_same(res.image, renderer.render(mesh, "gbuffer-test/torus", _table(B), other).image)


def test_another_mesh_misses_and_both_stay_cached(renderer):
    params = RenderParams.from_dict({"size": [96, 96]})
    torus, knot = builtins.torus(), builtins.knot()
    renderer.gbuffers.clear()
    assert not renderer.render(torus, "g/torus", _table(A), params).info["gbuffer_hit"]
    assert not renderer.render(knot, "g/knot", _table(A), params).info["gbuffer_hit"]
    assert renderer.render(torus, "g/torus", _table(B), params).info["gbuffer_hit"]
    assert renderer.render(knot, "g/knot", _table(B), params).info["gbuffer_hit"]


def test_gbuffer_cache_is_bounded_and_recycles(gl_ctx, renderer):
    from renderer.gl.gbuffer import BYTES_PER_SAMPLE, GBufferCache

    size = (64, 48)
    one = size[0] * size[1] * 4 * BYTES_PER_SAMPLE
    cache = GBufferCache(gl_ctx, max_bytes=2 * one, max_entries=4, before_release=renderer._unbind)
    for i in range(6):  # an orbit: a new key every frame
        g, hit = cache.get(("mesh", i), size, 4)
        assert not hit and g.nbytes == one
    assert len(cache) == 2 and cache.nbytes <= 2 * one
    assert cache.allocations == 2, "evicted buffers of the same shape are reused"
    assert cache.get(("mesh", 5), size, 4)[1] and not cache.get(("mesh", 0), size, 4)[1]
    # The newest entry always stays, however large.
    tiny = GBufferCache(gl_ctx, max_bytes=1, before_release=renderer._unbind)
    tiny.get(("a",), size, 1)
    tiny.get(("b",), size, 1)
    assert len(tiny) == 1 and ("b",) in tiny
    cache.clear()
    tiny.clear()
    assert gl_ctx.error == "GL_NO_ERROR"


def test_session_renderer_keeps_the_gbuffer_cache_bounded(renderer):
    mesh = builtins.cube()
    for yaw in range(0, 60, 10):
        renderer.render(
            mesh,
            "g/cube",
            _table(A),
            RenderParams.from_dict({"size": [64, 64], "camera": {"yaw": yaw}}),
        )
    assert len(renderer.gbuffers) <= renderer.gbuffers.max_entries
    assert renderer.gbuffers.nbytes <= renderer.gbuffers.max_bytes


@pytest.mark.parametrize(
    "antialias",
    [{"msaa": 4}, {"msaa": 4, "supersample": 2}, {"msaa": 1, "supersample": 3}],
)
@pytest.mark.parametrize("ramp", [A, B, SMOOTH], ids=["A-256", "B-64", "smooth-16"])
def test_the_split_composite_is_exact(renderer, antialias, ramp):
    """With several samples a pixel, the first composite over a G-buffer classifies its
    pixels and the next ones shade the interior ones once (composite.frag, CLASSIFY and
    UNIFORM): the two pictures are the same bytes, and the one shading every sample gives
    within 1/255 (its sum of equal samples rounds), at a few pixels."""
    mesh = builtins.knot()
    key = f"split-test/knot/{ramp.width}"
    params = RenderParams.from_dict(
        {"size": [96, 80], "antialias": antialias, "specular": True, "rim": True}
    )
    first = renderer.render(mesh, key, _table(ramp), params)
    split = renderer.render(mesh, key, _table(ramp), params)
    out = renderer._targets[(96, 80)]
    assert out.classified is not None and split.info["gbuffer_hit"]
    mixed = np.frombuffer(out.uniform.read(), np.float32).reshape(80, 96, 4)[..., 3] < -2.5
    assert 0.005 < mixed.mean() < 0.5  # silhouettes, lines and band edges, not the surface
    renderer.split_composite = False
    try:
        every = renderer.render(mesh, key, _table(ramp), params)
    finally:
        renderer.split_composite = True
    assert every.info["gbuffer_hit"]
    assert np.array_equal(first.image, split.image)
    off = np.abs(split.image.astype(int) - every.image).max(axis=2)
    assert off.max() <= 1 and (off > 0).mean() < 0.03


def test_a_ramp_of_another_width_or_a_redrawn_frame_is_classified_again(renderer):
    """The classification holds for one G-buffer's contents and one table width: a band edge
    falls elsewhere in a table of another width, and a moved camera moves every edge."""
    mesh = builtins.torus()
    steps = [(0, A), (0, B), (0, A), (15, A), (15, B)]

    def params(yaw):
        return RenderParams.from_dict({"size": [64, 64], "camera": {"yaw": yaw}})

    renderer.split_composite = False
    try:
        every = [renderer.render(mesh, "reclassify", _table(r), params(y)).image for y, r in steps]
    finally:
        renderer.split_composite = True
    for (yaw, ramp), want in zip(steps, every, strict=True):
        for _ in range(2):  # the classifying composite, then the split one
            got = renderer.render(mesh, "reclassify", _table(ramp), params(yaw)).image
            assert np.abs(got.astype(int) - want).max() <= 1, (yaw, ramp.width)


def test_another_look_between_two_ramp_changes_keeps_the_classification(renderer):
    """Only the classifying composite writes the map and its depth: a halftone frame over the
    same G-buffer leaves them, so the next cel frame is split at once, and still exact."""
    mesh = builtins.torus()
    cel = RenderParams.from_dict({"size": [64, 64]})
    dots = RenderParams.from_dict({"size": [64, 64], "style": "halftone"})
    renderer.render(mesh, "keep-class", _table(A), cel)  # classifies
    out = renderer._targets[(64, 64)]
    classified = out.classified
    assert classified is not None
    renderer.render(mesh, "keep-class", _table(A), dots)
    assert out.classified == classified
    got = renderer.render(mesh, "keep-class", _table(A), cel).image
    renderer.split_composite = False
    try:
        want = renderer.render(mesh, "keep-class", _table(A), cel).image
    finally:
        renderer.split_composite = True
    assert np.abs(got.astype(int) - want).max() <= 1
