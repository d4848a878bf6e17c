"""The tonal art map generator (renderer/render/tam.py), without GL."""

import numpy as np
import pytest

from renderer.render import tam


@pytest.mark.parametrize("tones, cross_from", [(2, None), (4, None), (6, 4), (9, 1), (9, 9)])
def test_tones_are_nested_and_darken(tones, cross_from):
    m = tam.generate(tones, 128, 1.5, 4.0, cross_from, seed=7)
    assert m.tones.shape == (tones, 128, 128)
    assert ((m.tones >= 0) & (m.tones <= 1)).all()
    # Nested: every stroke (every inked texel, to its full ink) of a lighter tone is in each
    # darker one.
    assert (np.diff(m.tones, axis=0) >= 0).all()
    cov = m.coverage
    assert (np.diff(cov) > 0.02).all(), cov
    assert cov[0] > 0.02, "the lightest tone has strokes; bare paper is the ramp's white"


def test_coverage_steps_evenly_to_solid_ink():
    # Tone t of N is what the hatching style shows for ink t / N: strokes are added to it
    # until its mean ink is that (the ramp's tone), and the darkest is the ramp's black.
    m = tam.generate(6, 256, 1.5, 4.0, 4, seed=1)
    assert m.target == pytest.approx(np.arange(1, 7) / 6)
    assert np.abs(m.coverage - m.target).max() < 0.01, m.coverage
    assert m.coverage[-1] == 1.0


def test_cross_hatching_starts_at_the_chosen_tone():
    m = tam.generate(6, 128, 1.0, 4.0, 3, seed=2)

    # Horizontal strokes only: every column of the map is the same set of rows; crossing
    # strokes break that.
    def crossed(tone):
        return bool(
            np.any(np.abs(np.diff(tone, axis=1)).sum(0) > 0) and np.any(tone.min(axis=0) > 0)
        )

    assert not any(crossed(m.tones[t]) for t in (0, 1))
    assert crossed(m.tones[4])  # (the darkest, tone 6, is solid)


def test_a_seed_gives_the_same_map_and_another_seed_another():
    a = tam.generate(5, 64, 1.5, 4.0, None, seed=3).tones
    assert np.array_equal(a, tam.generate.__wrapped__(5, 64, 1.5, 4.0, None, seed=3).tones)
    assert not np.array_equal(a, tam.generate(5, 64, 1.5, 4.0, None, seed=4).tones)


def test_maps_tile():
    m = tam.generate(4, 64, 2.0, 5.0, 2, seed=5)
    darkest = m.tones[-1]
    # The rows are spread over the whole map at one pitch, including across the edge.
    rows = darkest.mean(axis=1) > 0.5
    gaps = np.diff(np.flatnonzero(np.r_[rows, rows]))
    assert gaps.max() <= 7
