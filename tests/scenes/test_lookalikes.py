"""Look-alike states: hand-made features with known twins; the draw risk against a count."""

from itertools import combinations

import numpy as np
import pytest

from pipeline.scenes.lookalikes import lookalikes


def _features():
    rng = np.random.default_rng(0)
    f = rng.normal(size=(6, 8))
    f[4] = 3.0 * f[1]          # the same direction, another brightness: one picture to a cosine
    f[5] = f[2] + 1e-3 * rng.normal(size=8)
    return f


def test_twins_are_found_and_others_are_not():
    la = lookalikes(_features(), threshold=0.999)
    assert la.twin[1] == 4 and la.twin[4] == 1 and la.twin[2] == 5 and la.twin[5] == 2
    assert la.has_twin.tolist() == [False, True, True, False, True, True]
    assert la.cosine[1] == pytest.approx(1.0) and la.cosine[0] < 0.999


def test_a_zero_row_is_like_nothing_and_one_state_has_no_twin():
    f = _features()
    f[0] = 0.0
    assert not lookalikes(f).has_twin[0]
    one = lookalikes(np.ones((1, 3)))
    assert one.twin.tolist() == [-1] and not one.has_twin.any()


def test_draw_risk_counts_the_draws_that_hold_a_twin():
    la = lookalikes(_features(), threshold=0.999)
    draws = list(combinations(range(6), 2))
    assert la.draw_risk(2) == pytest.approx(sum(la.has_twin[list(d)].any() for d in draws) / len(draws))
    assert la.draw_risk(1, pool=np.array([0, 3])) == 0.0
    with pytest.raises(ValueError, match="cannot draw 3"):
        la.draw_risk(3, pool=np.array([0, 3]))


def test_pixel_twins_and_the_nearest_images():
    from pipeline.scenes.lookalikes import nearest_image_rms, pixel_twins

    rng = np.random.default_rng(0)
    obs = rng.integers(0, 256, size=(5, 8, 8, 3), dtype=np.uint8)
    obs[3] = obs[1]
    assert pixel_twins(obs).tolist() == [False, True, False, True, False]
    assert nearest_image_rms(obs, stride=1) == 0.0
    obs[3, 0, 0, 0] ^= 1  # one level in one channel of one pixel
    assert not pixel_twins(obs).any()
    assert np.isclose(nearest_image_rms(obs, stride=1), np.sqrt(1 / (8 * 8 * 3)))
    flat = np.full((2, 4, 4, 3), 10, np.uint8)
    flat[1] += 6
    assert np.isclose(nearest_image_rms(flat), 6.0)


def test_most_alike_looks_only_among_the_pool_and_never_at_itself():
    from pipeline.scenes.lookalikes import most_alike

    f = _features()  # 4 is 1 scaled, 5 is 2 plus a little noise
    unit = f / np.linalg.norm(f, axis=1, keepdims=True)
    alike, cos = most_alike(f, [1, 4, 2], among=[1, 3, 4])
    assert alike[:2].tolist() == [4, 1] and cos[:2] == pytest.approx([1.0, 1.0])
    # 2's twin (5) is outside the pool: its look-alike is the best of 1, 3 and 4 by hand
    by_hand = {j: float(unit[2] @ unit[j]) for j in (1, 3, 4)}
    assert cos[2] == pytest.approx(max(by_hand.values())) and cos[2] < lookalikes(f).cosine[2]
    assert by_hand[int(alike[2])] == pytest.approx(cos[2])
    alone = most_alike(f, [0], among=[0])
    assert alone[0].tolist() == [-1] and np.isnan(alone[1][0])
    assert most_alike(f, [0], among=[])[0].tolist() == [-1]
