"""Table 1's normalisation against hand-computed values."""

import numpy as np
import pandas as pd
import pytest

from pipeline.common.errors import ConfigError
from pipeline.nav.metrics import per_target, scene_stats, spl, summary, t_interval, table1


def _records(schedule, seed, scene, per_target_steps, trials=2):
    rows = []
    for t, steps in enumerate(per_target_steps):
        for k in range(trials):
            rows.append(dict(schedule=schedule, seed=seed, scene=scene, target=t, start=k, steps=steps,
                             success=steps < 100, shortest=min(steps, 4)))
    return rows


def test_scene_stats_hand_computed():
    """The per-scene values Table 1 divides; a target without a success drops out of the
    successes reading, and a scene with none has no row."""
    df = pd.DataFrame(_records("drl1", 0, "a", [10, 20, 30]) + _records("drl1", 0, "b", [200, 200])
                      + _records("il1", 0, "a", [10, 200]))
    s = scene_stats(df).set_index(["schedule", "scene"])
    assert tuple(s.loc[("drl1", "a"), ["max", "min", "mean"]]) == (30, 10, 20)
    assert s.loc[("drl1", "a"), "std"] == pytest.approx(np.sqrt(200 / 3))
    assert s.loc[("il1", "a"), "mean"] == 105  # the cap reading: failures count their steps
    ok = scene_stats(df, failures="successes").set_index(["schedule", "scene"])
    assert tuple(ok.loc[("il1", "a"), ["max", "min", "mean", "std"]]) == (10, 10, 10, 0)
    assert ("drl1", "b") not in ok.index


def test_table1_normalisation_hand_computed():
    # scene a: DRL1 targets (10, 20, 30) ; IL (5, 40, 45)  -> max 150, min 50, mean 150
    # scene b: DRL1 (100, 100, 100), IL (50, 50, 50)       -> max 50, min 50, mean 50; DRL1's std is 0
    rows = (_records("drl1", 0, "a", [10, 20, 30]) + _records("il1", 0, "a", [5, 40, 45])
            + _records("drl1", 0, "b", [100, 100, 100], trials=1) + _records("il1", 0, "b", [50, 50, 50], trials=1))
    t = table1(pd.DataFrame(rows), "drl1")
    assert t.loc["drl1", "mean"] == pytest.approx(100.0)
    assert t.loc["il1", "max"] == pytest.approx((150 + 50) / 2)
    assert t.loc["il1", "min"] == pytest.approx((50 + 50) / 2)
    assert t.loc["il1", "mean"] == pytest.approx((150 + 50) / 2)
    # the zero denominator is named, not divided by: the std cell is scene a's alone
    assert t.attrs["zero_denominators"] == [(0, "b", "std")]
    std_a = np.std([5, 40, 45]) / np.std([10, 20, 30]) * 100
    assert t.loc["il1", "std"] == pytest.approx(std_a)
    # one seed: no interval at all (not a zero-width one)
    assert np.isnan(t.loc["il1", "mean_lo"]) and np.isnan(t.loc["il1", "mean_hi"])
    assert t.loc["il1", "seeds"] == 1


def test_table1_t_interval_over_seeds_hand_computed():
    # per-seed IL 2 / DRL 1 ratios 100, 200, 300: mean 200, sd 100, t(0.975, 2) = 4.302653
    rows = []
    for seed, scale in enumerate([1.0, 2.0, 3.0]):
        rows += _records("drl1", seed, "a", [10, 20, 30])
        rows += _records("il2", seed, "a", [10 * scale, 20 * scale, 30 * scale])
    t = table1(pd.DataFrame(rows), "drl1")
    half = 4.302653 * 100 / np.sqrt(3)
    assert t.loc["il2", "mean"] == pytest.approx(200.0)
    assert (t.loc["il2", "mean_lo"], t.loc["il2", "mean_hi"]) == pytest.approx((200 - half, 200 + half), rel=1e-6)
    # DRL 1 is 100 within every seed: its interval is the point itself
    assert (t.loc["drl1", "mean_lo"], t.loc["drl1", "mean_hi"]) == pytest.approx((100.0, 100.0))
    assert "Student-t" in t.attrs["interval"]
    with pytest.raises(ValueError, match="baseline"):
        table1(pd.DataFrame(rows), "nope")
    with pytest.raises(ValueError, match="report.interval"):
        table1(pd.DataFrame(rows), "drl1", interval="percentile")


def test_t_interval_by_hand():
    m, lo, hi = t_interval([1.0, 2.0, 3.0, 4.0])
    half = 3.182446 * np.std([1, 2, 3, 4], ddof=1) / 2
    assert m == 2.5 and (lo, hi) == pytest.approx((2.5 - half, 2.5 + half), rel=1e-6)
    assert t_interval([5.0])[0] == 5.0 and np.isnan(t_interval([5.0])[1])


def test_hierarchical_bootstrap_resamples_targets_paired():
    # one seed, DRL 1 targets (20, 20), IL 1 (10, 30): a resample of the two targets gives IL 1 / DRL 1
    # = 50 (both 10s), 100 (one of each) or 150 (both 30s), each drawn for numerator and
    # denominator alike, so the 95% interval is [50, 150]; the t-interval has none (one seed)
    rows = _records("drl1", 0, "a", [20, 20]) + _records("il1", 0, "a", [10, 30])
    b = table1(pd.DataFrame(rows), "drl1", interval="bootstrap", n_boot=400, seed=1)
    assert b.loc["il1", "mean"] == pytest.approx(100.0)
    assert (b.loc["il1", "mean_lo"], b.loc["il1", "mean_hi"]) == (50.0, 150.0)
    assert (b.loc["drl1", "mean_lo"], b.loc["drl1", "mean_hi"]) == (100.0, 100.0)
    assert "hierarchical" in b.attrs["interval"]
    # a schedule that is exactly twice DRL 1 on every target and seed stays at 200 in every resample
    rows = []
    for seed in range(3):
        rows += _records("drl1", seed, "a", [10 + seed, 20, 35]) + _records("il2", seed, "a", [20 + 2 * seed, 40, 70])
    b = table1(pd.DataFrame(rows), "drl1", interval="bootstrap", n_boot=200)
    assert (b.loc["il2", "mean_lo"], b.loc["il2", "mean"], b.loc["il2", "mean_hi"]) == pytest.approx((200, 200, 200))


def test_failed_pair_and_spl():
    df = pd.DataFrame([
        dict(schedule="s", seed=0, scene="a", target=0, start=0, steps=10000, success=False, shortest=3),
        dict(schedule="s", seed=0, scene="a", target=0, start=1, steps=10000, success=False, shortest=3),
        dict(schedule="s", seed=0, scene="a", target=0, start=2, steps=6, success=True, shortest=3),
        dict(schedule="s", seed=0, scene="a", target=1, start=0, steps=3, success=True, shortest=3),
    ])
    pt = per_target(df)
    assert pt.pair_failed.tolist() == [True, False]
    assert spl(df).tolist() == [0.0, 0.0, 0.5, 1.0]
    assert summary(df).loc["s", ("failed_pairs", "mean")] == 1
    # median over starts of steps / shortest: target 0 (3333, 3333, 2) -> not within 2x; target 1 (1) -> within
    assert pt.median_over_shortest.tolist() == pytest.approx([10000 / 3, 1.0])
    assert pt.pair_within.tolist() == [False, True] and summary(df).loc["s", ("pairs_within", "mean")] == 0.5


def test_a_pair_within_2x_is_judged_by_its_median_start():
    def rows(steps, success, shortest=4):
        return [dict(schedule="s", seed=0, scene="a", target=0, start=i, steps=n, success=ok, shortest=shortest)
                for i, (n, ok) in enumerate(zip(steps, success))]

    # ratios 1 and 3: the median, 2, is within; 1 and 3.5 is not; two of three at the cap is not
    assert per_target(pd.DataFrame(rows([4, 12], [True, True]))).pair_within.tolist() == [True]
    assert per_target(pd.DataFrame(rows([4, 14], [True, True]))).pair_within.tolist() == [False]
    assert per_target(pd.DataFrame(rows([4, 500, 500], [True, False, False]))).pair_within.tolist() == [False]
    # a start at the target (shortest 0) counts its steps over 1, never divides by 0
    assert per_target(pd.DataFrame(rows([0, 1], [True, True], shortest=0))).pair_within.tolist() == [True]


def test_failures_counted_both_ways_by_hand():
    # DRL 1: target 0 trials (10, 20), target 1 (30, 30)      -> at cap: 15, 30;  successes: 15, 30
    # IL 1:  target 0 trials (cap 1000 failed, 10), target 1 (1000 failed, 1000 failed)
    #        at cap: 505, 1000 -> mean 752.5 -> 752.5 / 22.5 x 100
    #        successes only: target 0 -> 10, target 1 drops out of both sides (IL 1 never reached
    #        it), so DRL 1 is read over target 0 too -> 10 / 15 x 100; one target: DRL 1's std is 0
    def row(s, t, k, steps, ok):
        return dict(schedule=s, seed=0, scene="a", target=t, start=k, steps=steps, success=ok, shortest=3)

    df = pd.DataFrame([row("drl1", 0, 0, 10, True), row("drl1", 0, 1, 20, True), row("drl1", 1, 0, 30, True),
                       row("drl1", 1, 1, 30, True), row("il1", 0, 0, 1000, False), row("il1", 0, 1, 10, True),
                       row("il1", 1, 0, 1000, False), row("il1", 1, 1, 1000, False)])
    cap = table1(df, "drl1")
    ok = table1(df, "drl1", failures="successes")
    assert cap.loc["il1", "mean"] == pytest.approx(752.5 / 22.5 * 100)
    assert ok.loc["il1", "mean"] == pytest.approx(10 / 15 * 100)
    assert ok.loc["il1", "max"] == pytest.approx(10 / 15 * 100) and np.isnan(ok.loc["il1", "std"])
    assert ok.loc["drl1", "mean"] == pytest.approx(100.0)
    from pipeline.nav.metrics import geometric_table1, paired_log_ratio

    assert geometric_table1(df, "drl1", failures="successes").loc["il1", "mean"] == pytest.approx(10 / 15 * 100)
    assert np.exp(paired_log_ratio(df, "il1", "drl1", failures="successes")[0]) == pytest.approx(10 / 15)
    assert cap.loc["il1", "failure_rate"] == ok.loc["il1", "failure_rate"] == pytest.approx(0.75)
    assert cap.loc["drl1", "failure_rate"] == 0.0
    with pytest.raises(ValueError, match="report.failures"):
        table1(df, "drl1", failures="ignore")


def test_geometric_table1_hand_computed():
    """Log ratios per (seed, scene), averaged over scenes, t-interval over seeds, back as ratios:
    IL 2 is 2x DRL 1 on scene a and 0.5x on scene b in seed 0 (log mean 0: 100), 4x and 1x in
    seed 1 (log mean log 2: 200). Arithmetic would read (200 + 50) / 2 = 125 for seed 0."""
    rows = []
    for seed, (fa, fb) in enumerate([(2.0, 0.5), (4.0, 1.0)]):
        rows += _records("drl1", seed, "a", [10, 20, 30]) + _records("drl1", seed, "b", [40, 40])
        rows += _records("il2", seed, "a", [10 * fa, 20 * fa, 30 * fa]) + _records("il2", seed, "b", [40 * fb, 40 * fb])
    df = pd.DataFrame(rows)
    from pipeline.nav.metrics import geometric_table1, paired_log_ratio

    g = geometric_table1(df, "drl1")
    d = [0.0, np.log(2.0)]  # per-seed mean log ratios
    half = 12.706205 * np.std(d, ddof=1) / np.sqrt(2)  # t(0.975, 1)
    assert g.loc["il2", "mean"] == pytest.approx(100 * np.sqrt(2.0))  # exp(mean of 0 and log 2)
    assert (g.loc["il2", "mean_lo"], g.loc["il2", "mean_hi"]) == pytest.approx(
        (100 * np.exp(np.mean(d) - half), 100 * np.exp(np.mean(d) + half)), rel=1e-6)
    assert g.loc["drl1", "mean"] == pytest.approx(100.0) and g.loc["il2", "seeds"] == 2
    assert table1(df, "drl1").loc["il2", "mean"] == pytest.approx(((200 + 50) / 2 + (400 + 100) / 2) / 2)
    # scene b's std is 0 on both sides: its log ratio is undefined, so it is left out and named
    assert g.loc["il2", "std"] == pytest.approx(100 * 2 ** 1.5)  # scene a's alone: ratios 2 and 4
    assert ("il2", 0, "b", "std") in g.attrs["dropped"] and "log scale" in g.attrs["interval"]
    # the paired comparison without the baseline: IL 2 / DRL 1 directly, same numbers on the log scale
    m, lo, hi, n = paired_log_ratio(df, "il2", "drl1", "mean")
    assert (m, n) == (pytest.approx(np.log(2.0) / 2), 2)
    assert (lo, hi) == pytest.approx((np.mean(d) - half, np.mean(d) + half), rel=1e-6)
    assert paired_log_ratio(df, "il2", "nope")[3] == 0


def test_paired_claims_decide_where_marginal_intervals_overlap():
    """IL 2 and DRL 2 swing together across seeds while DRL 1 does not: normalised by DRL 1 their
    t-intervals overlap (inconclusive by the arithmetic rule); the paired log ratio IL 2 / DRL 2
    is 0.8 in every seed (reproduced)."""
    from pipeline.nav.report import claims, paired_claims

    rows = []
    for seed, scale in enumerate([1.0, 3.0, 0.4]):
        rows += _records("drl1", seed, "a", [10, 30])
        for sched, f in (("drl2", 1.0), ("il2", 0.8)):
            rows += _records(sched, seed, "a", [10 * scale * f, 30 * scale * f])
    df = pd.DataFrame(rows)
    paired = {c["claim"]: c for c in paired_claims(df)}
    marginal = {c["claim"]: c["verdict"] for c in claims(table1(df, "drl1"), {"drl2": 3, "il2": 3})}
    beats = "IL 2 beats DRL 2 in average steps"
    assert marginal[beats] == "inconclusive"
    assert paired[beats]["verdict"] == "reproduced" and "0.80 [0.80, 0.80] (3 seeds)" in paired[beats]["ours"]
    assert paired["IL 1 is worse than DRL 1"]["verdict"] == "not run"
    # the other way round is "not reproduced"; one seed decides nothing
    flipped = df.assign(schedule=df.schedule.replace({"il2": "drl2", "drl2": "il2"}))
    assert {c["claim"]: c for c in paired_claims(flipped)}[beats]["verdict"] == "not reproduced"
    assert {c["verdict"] for c in paired_claims(df[df.seed == 0]) if c["ours"] != "-"} == {"inconclusive"}
    # the bootstrap decides the same; over one seed its interval exists, and still decides nothing
    boot = {c["claim"]: c for c in paired_claims(df, interval="bootstrap", n_boot=200)}
    assert boot[beats]["verdict"] == "reproduced" and "0.80 [0.80, 0.80] (3 seeds)" in boot[beats]["ours"]
    one = {c["claim"]: c for c in paired_claims(df[df.seed == 0], interval="bootstrap", n_boot=200)}
    assert one[beats]["verdict"] == "inconclusive" and "[0.80, 0.80] (1 seed)" in one[beats]["ours"]


def test_geometric_bootstrap_resamples_targets_within_a_seed_and_is_paired():
    """The log scale's bootstrap: with one seed it resamples the targets of each scene. Where every
    target's ratio is the same (IL 2 = 2 x DRL 1 on each), every resample gives log 2, so the
    interval is the point; where the ratio differs by target, the interval holds the point and lies
    within the range of one-target ratios, while the t-interval over one seed is no interval. The
    percentile bootstrap of the mean over seeds of the arithmetic path draws the same resamples."""
    from pipeline.nav.metrics import _resampled, geometric_table1, paired_log_ratio

    same = pd.DataFrame(_records("drl1", 0, "a", [10, 20, 30]) + _records("il2", 0, "a", [20, 40, 60]))
    g = geometric_table1(same, "drl1", interval="bootstrap", n_boot=200)
    assert (g.loc["il2", "mean"], g.loc["il2", "mean_lo"], g.loc["il2", "mean_hi"]) == pytest.approx((200, 200, 200))
    assert "bootstrap" in g.attrs["interval"]
    assert np.isnan(geometric_table1(same, "drl1").loc["il2", "mean_lo"])  # t over one seed: none
    # per-target ratios 1, 2, 4 (failures would be at the cap; these all succeed)
    mixed = pd.DataFrame(_records("drl1", 0, "a", [10, 20, 20]) + _records("il2", 0, "a", [10, 40, 80]))
    m, lo, hi, n = paired_log_ratio(mixed, "il2", "drl1", "mean", interval="bootstrap", n_boot=500)
    assert m == pytest.approx(np.log((10 + 40 + 80) / (10 + 20 + 20))) and n == 1
    assert np.log(1.0) <= lo < m < hi <= np.log(4.0)
    # the same seed gives the same draws; a different one, other draws
    assert paired_log_ratio(mixed, "il2", "drl1", interval="bootstrap", n_boot=500) == (m, lo, hi, n)
    grid = np.arange(12, dtype=float).reshape(2, 1, 1, 6)
    a, b = next(_resampled(grid, 1, 0)), next(_resampled(grid, 1, 1))
    assert np.array_equal(a[0] + 6, a[1]) and not np.array_equal(a, b)  # both schedules, one draw
    with pytest.raises(ValueError, match="report.interval"):
        geometric_table1(same, "drl1", interval="jackknife")


@pytest.mark.parametrize("factors,expected", [((1.04, 1.06, 1.05), "reproduced"), ((1.5, 1.6, 1.7), "not reproduced"),
                                              ((0.7, 1.0, 1.4), "inconclusive")])
def test_paired_close_to_uses_the_equivalence_band_on_the_log_scale(factors, expected):
    from pipeline.nav.report import paired_claims

    rows = []
    for seed, f in enumerate(factors):
        rows += _records("drl1", seed, "a", [10 * (seed + 1), 20]) + _records("il1_drl1", seed, "a", [10 * (seed + 1) * f, 20 * f])
    got = {c["claim"]: c["verdict"] for c in paired_claims(pd.DataFrame(rows))}
    assert got["IL 1 + DRL 1 is close to DRL 1 (within 15%)"] == expected


def test_reference_rows_are_normalised_within_every_seed(tmp_path):
    """Seed k of the random walk ran on split k; each seed's row divides by that seed's DRL 1
    (here 10 and 40 steps against its 20 and 80: ratios 200 and 200), not by seed 0's alone (200
    and 800)."""
    from pipeline.nav.evaluation import REFERENCE_POLICIES
    from pipeline.nav.records import read_records

    def write(schedule, seed, steps):
        d = tmp_path / schedule / f"seed{seed}"
        d.mkdir(parents=True)
        pd.DataFrame(_records(schedule, seed, "a", steps)).to_csv(d / "episodes.csv", index=False)

    write("drl1", 0, [10, 10])
    write("drl1", 1, [40, 40])
    for ref in REFERENCE_POLICIES:
        write(ref, 0, [20, 20])
    with pytest.raises(ConfigError, match=r"random/seed1/episodes.csv: missing; run `dvc repro evaluate_reference@random-1`"):
        read_records(tmp_path, ["drl1"], [0, 1])
    for ref in REFERENCE_POLICIES:
        write(ref, 1, [80, 80])
    records = read_records(tmp_path, ["drl1"], [0, 1])
    assert sorted(records.loc[records.schedule == "random", "seed"].unique()) == [0, 1]
    t = table1(records, "drl1")
    assert t.loc["random", "mean"] == pytest.approx(200.0)
    assert t.loc["random", "seeds"] == 2


def test_a_cell_set_by_the_cap_is_counted_and_marked():
    """Scene a: il1 fails target 2 (both trials at the cap), DRL 1 reaches everything; scene b:
    both reach everything. il1's Maximum is set by the cap in one scene of two (flagged at half),
    its other columns in none (one failed target of three); DRL 1's row is never bound."""
    from pipeline.nav.metrics import cap_bound_share
    from pipeline.nav.report import table1_markdown

    cap = 100
    rows = []
    for sched, fail in (("drl1", set()), ("il1", {("a", 2)})):
        for scene in ("a", "b"):
            for target in (1, 2, 3):
                for start in (0, 1):
                    bad = (scene, target) in fail
                    rows.append(dict(schedule=sched, seed=0, scene=scene, target=target, start=start,
                                     steps=cap if bad else 5 + target, success=not bad, shortest=3))
    df = pd.DataFrame(rows)
    share = cap_bound_share(df, "drl1")
    assert share.loc["il1", "max"] == 0.5 and share.loc["il1", "mean"] == 0.0
    assert (share.loc["drl1"] == 0.0).all()
    assert (cap_bound_share(df, "drl1", failures="successes") == 0.0).to_numpy().all()
    md = table1_markdown(table1(df, "drl1", order=["drl1", "il1"]))
    il1 = next(line for line in md.splitlines() if line.startswith("| IL 1 |"))
    assert il1.count("‡") == 1 and "set by the step cap" in md
    # with il1 failing target 2 in scene b as well, its minimum stays policy-set, its mean does not yet
    df.loc[(df.schedule == "il1") & (df.scene == "b") & (df.target == 2), ["steps", "success"]] = [cap, False]
    share = cap_bound_share(df, "drl1")
    assert share.loc["il1", "max"] == 1.0 and share.loc["il1", "min"] == 0.0 and share.loc["il1", "mean"] == 0.0
