"""Seed-pooled success rates: the design-effect interval and the verdict against the study, by hand."""

import pytest

from pipeline.usv.stats import compare_pooled, paper_count, paper_verdict, pool_seeds, wilson


def test_wilson_interval_by_hand():
    # 13/15: p = 0.8667, z = 1.96: centre (p + z^2/2n) / (1 + z^2/n) = 0.7919, half-width 0.1707
    lo, hi = wilson(13, 15)
    assert (lo, hi) == pytest.approx((0.6212, 0.9627), abs=5e-4)
    assert wilson(15, 15)[1] == 1.0 and wilson(15, 15)[0] == pytest.approx(0.7961, abs=5e-4)
    assert wilson(0, 15)[0] == 0.0
    with pytest.raises(ValueError, match="0 <= k <= n"):
        wilson(16, 15)


def test_seeds_that_agree_keep_the_pooled_binomial_interval():
    q = pool_seeds([15, 15, 15], [15, 15, 15])
    assert (q.k, q.n, q.seeds, q.deff) == (45, 45, 3, 1.0) and (q.low, q.high) == wilson(45, 45)
    # spread no larger than binomial noise: deff floors at 1
    q = pool_seeds([10, 11, 10, 11], [15] * 4)
    assert q.deff == 1.0 and (q.low, q.high) == wilson(42, 60)
    assert pool_seeds([7], [15]).deff == 1.0  # one seed: no spread to measure


def test_seeds_that_disagree_widen_the_interval_by_the_design_effect():
    # gaussian-positional GAIL's seeds: 12, 4, 13, 7, 2 of 15. p = 38/75; k_s - 15 p = 4.4, -3.6, 5.4,
    # -0.6, -5.6; the between-seed variance of p: 93.2 / (5 * 4 * 15^2) = 0.020711; the binomial
    # variance p (1 - p) / 75 = 0.0033327; deff = 6.2144, n_eff = 12.07
    q = pool_seeds([12, 4, 13, 7, 2], [15] * 5)
    assert q.deff == pytest.approx(6.2144, abs=1e-4) and q.n_eff == pytest.approx(12.0687, abs=1e-4)
    assert (q.low, q.high) == pytest.approx(wilson(38 / 75 * q.n_eff, q.n_eff))
    assert q.high - q.low > 2 * (wilson(38, 75)[1] - wilson(38, 75)[0])  # pooled 75 episodes claimed too much
    assert q.effective_counts() == (6, 12)
    # one seed at 2/15 beside four at 15/15 (categorical-radar GAIL): deff 15.7 is capped at the 15
    # starts of a seed, so the five seeds count as five trials
    q = pool_seeds([15, 15, 15, 2, 15], [15] * 5)
    assert q.deff == 15.0 and q.effective_counts() == (4, 5)
    with pytest.raises(ValueError, match="one 0 <= k <= n"):
        pool_seeds([16], [15])


def test_verdicts_against_the_study_use_both_samples_and_the_seeds():
    assert paper_count(86.6) == 13 and paper_count(53.3) == 8 and paper_count(100.0) == 15
    agree = pool_seeds([15, 15, 15], [15] * 3)
    # 45/45 vs 15/15: no difference (p = 1) and our interval [0.921, 1] lies inside [0.796, 1]
    assert paper_verdict(agree, 15) == ("reproduced", pytest.approx(1.0))
    # 45/45 vs 13/15: Fisher p = C(15, 2) / C(60, 2) = 105 / 1770 = 0.0593 > 0.05, but our interval
    # reaches above the study's [0.621, 0.963]: inconclusive
    verdict, p = paper_verdict(agree, 13)
    assert verdict == "inconclusive" and p == pytest.approx(105 / 1770)
    assert paper_verdict(agree, 8)[0] == "not reproduced"
    # pooled as 75 independent episodes, 38/75 against 13/15 differs (p = 0.011); on the effective
    # 6/12, Fisher's p = 0.0870: the seeds' spread leaves it open
    spread = pool_seeds([12, 4, 13, 7, 2], [15] * 5)
    assert paper_verdict(spread, 13) == ("inconclusive", pytest.approx(0.0870, abs=1e-4))
    assert paper_verdict(spread, 15)[0] == "not reproduced"  # 6/12 against 15/15 still differs
    # 62/75 "inside" the study's 13/15 when pooled; one failing seed of five makes it 4/5: inconclusive
    assert paper_verdict(pool_seeds([15, 15, 15, 2, 15], [15] * 5), 13)[0] == "inconclusive"


def test_two_pooled_rates_are_compared_on_their_effective_counts():
    a, b = pool_seeds([15, 15, 15, 2, 15], [15] * 5), pool_seeds([15] * 5, [15] * 5)
    # 4/5 against 75/75: the one failure of 80 trials falls among a's 5 with probability 5 / 80, and
    # the other table (it falls among b's) is likelier, so Fisher's two-sided p = 0.0625; pooled as
    # 62/75 against 75/75 the same runs would read p = 0.00014
    assert compare_pooled(a, b) == pytest.approx(5 / 80)
