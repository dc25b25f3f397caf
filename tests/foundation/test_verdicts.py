"""Three-way verdicts of the study's claims from interval tables, by hand."""

import numpy as np
import pandas as pd
import pytest

from pipeline.nav.report import claims, close_verdict, verdict


def test_verdict_three_ways():
    a_low, b_high = (50.0, 40.0, 60.0), (100.0, 90.0, 110.0)
    assert verdict(a_low, b_high, less=True) == "reproduced"          # a wholly below b, as claimed
    assert verdict(a_low, b_high, less=False) == "not reproduced"     # claimed above, found below
    overlap = (95.0, 70.0, 120.0)
    assert verdict(overlap, b_high, less=True) == "inconclusive" == verdict(overlap, b_high, less=False)
    assert verdict(a_low, b_high, less=True, seeds_ok=False) == "inconclusive"  # one seed: no interval


def test_close_verdict_within_15_percent():
    assert close_verdict((105.0, 90.0, 112.0)) == "reproduced"
    assert close_verdict((150.0, 130.0, 170.0)) == "not reproduced"
    assert close_verdict((110.0, 80.0, 140.0)) == "inconclusive"


def test_claims_read_the_table():
    rows = {"drl1": (100, 100, 100), "il1": (300, 250, 350), "drl2": (90, 85, 95), "il2": (95, 60, 130),
            "drl1_il1": (80, 70, 90), "il1_drl1": (101, 95, 108)}
    table = pd.DataFrame({sched: {"mean": v, "mean_lo": lo, "mean_hi": hi, "min": v, "min_lo": lo, "min_hi": hi}
                          for sched, (v, lo, hi) in rows.items()}).T
    got = {c["claim"]: c["verdict"] for c in claims(table, {s: 3 for s in rows})}
    assert got["IL 2 beats DRL 2 in average steps"] == "inconclusive"
    assert got["IL 1 is worse than DRL 1"] == "reproduced"
    assert got["DRL 1 + IL 1 is worse than DRL 1"] == "not reproduced"
    assert got["IL 1 + DRL 1 is close to DRL 1 (within 15%)"] == "reproduced"


def test_novelty_is_the_nearest_training_target_by_hand():
    from pipeline.nav.report import novelty, novelty_data

    # a line 0 - 1 - 2 - 3 - 4 with one-way 4 -> 0; training targets 0 and 4
    d = np.array([[0, 1, 2, 3, 4],
                  [1, 0, 1, 2, 3],
                  [2, 1, 0, 1, 2],
                  [3, 2, 1, 0, 1],
                  [1, 2, 3, 4, 0]])
    # target 1: from 0 one step, from 4 two -> 1; target 3: from 0 three, from 4 four -> 3
    assert novelty(d, [0, 4], [1, 3]) == {1: 1, 3: 3}
    assert novelty(np.array([[0, -1], [-1, 0]]), [0], [1]) == {1: -1}  # unreachable
    rec = pd.DataFrame([dict(schedule="il1", seed=0, scene="a", target=1, start=0, steps=4, success=True, shortest=2),
                        dict(schedule="il1", seed=0, scene="a", target=1, start=1, steps=8, success=True, shortest=2),
                        dict(schedule="il1", seed=0, scene="a", target=3, start=0, steps=9, success=True, shortest=3)])
    nov = pd.DataFrame({"scene": ["a", "a"], "target": [1, 3], "novelty": [1, 3]})
    out = novelty_data(rec, nov).set_index("target")
    assert out.loc[1, "ratio"] == pytest.approx(6 / 2) and out.loc[3, "ratio"] == pytest.approx(3.0)
    assert out.loc[3, "novelty"] == 3


def _line_distances():
    # a line 0 - 1 - 2 - 3 - 4, both ways: steps = |i - j|
    return np.abs(np.arange(5)[:, None] - np.arange(5)[None, :])


def test_the_lookalike_is_the_most_similar_training_target_and_its_distance_by_hand():
    from pipeline.nav.report import lookalike_of

    f = np.array([[1.0, 0.0], [0.0, 1.0], [0.9, 0.1], [0.6, 0.8], [0.1, 1.0]])
    # target 2 points almost as 0 does (cosine 0.994), target 1 almost as 4 (0.995); 3 trains but is
    # less alike to either; 0 is 2 steps from 2, 4 is 3 steps from 1
    d = _line_distances()
    d[2, 0], d[1, 4] = 7, 6  # one-way detours back: the distance counted is from the look-alike to the target
    got = lookalike_of(f, d, train_targets=[0, 3, 4], eval_targets=[2, 1])
    assert got[2][0] == 0 and got[2][2] == 2 and got[2][1] == pytest.approx(0.9 / np.hypot(0.9, 0.1))
    assert got[1][0] == 4 and got[1][2] == 3 and got[1][1] == pytest.approx(1.0 / np.hypot(0.1, 1.0))
    assert lookalike_of(f, _line_distances(), [], [2]) == {2: (-1, pytest.approx(np.nan, nan_ok=True), -1)}


def _lookalike_data():
    from pipeline.nav.report import novelty_data

    trials = []
    # il1 reaches target 1 (look-alike 2 steps away) always; target 3 (look-alike 9 steps away) in
    # one trial of four, its failed trials ending 8, 9 and 12 steps from it; random reaches both
    for start, ok, end in [(0, True, 0), (2, True, 0)]:
        trials.append(dict(schedule="il1", seed=0, scene="a", target=1, start=start, steps=5, success=ok,
                           shortest=2, final_distance=end))
    for start, ok, end in [(0, True, 0), (1, False, 8), (2, False, 9), (4, False, 12)]:
        trials.append(dict(schedule="il1", seed=0, scene="a", target=3, start=start, steps=10 if ok else 100,
                           success=ok, shortest=3, final_distance=end))
    for t in (1, 3):
        trials.append(dict(schedule="random", seed=0, scene="a", target=t, start=0, steps=50, success=True,
                           shortest=2, final_distance=0))
    nov = pd.DataFrame({"scene": ["a", "a"], "target": [1, 3], "novelty": [1, 1], "lookalike": [7, 8],
                        "lookalike_cosine": [0.95, 0.993], "lookalike_distance": [2, 9]})
    return novelty_data(pd.DataFrame(trials), nov)


def test_failed_trials_end_where_the_records_say_and_the_bands_count_targets():
    from pipeline.nav.report import lookalike_markdown, novelty_markdown

    data = _lookalike_data()
    il1 = data[data.schedule == "il1"].set_index("target")
    assert il1.loc[3, "success_rate"] == pytest.approx(0.25) and il1.loc[3, "failed_final_distance"] == 9.0
    assert np.isnan(il1.loc[1, "failed_final_distance"])  # no failed trial
    md = lookalike_markdown(data, ["il1", "random"])
    row = next(line for line in md.splitlines() if line.startswith("| IL 1 |"))
    assert row.startswith("| IL 1 | 100.0% (n=1) | - | 25.0% (n=1) | - |")
    assert "1 of 2 target-seed pairs have a twin" in md            # target 3's cosine 0.993 >= 0.99
    assert "this axis does not vary" in novelty_markdown(data, ["il1"])  # every novelty is 1


def test_hard_targets_lists_only_what_the_trained_schedules_miss():
    from pipeline.nav.report import hard_targets, hard_targets_markdown

    md = hard_targets_markdown(hard_targets(_lookalike_data(), ["il1"]))
    rows = [line for line in md.splitlines() if line.startswith("| 0 |")]
    assert rows == ["| 0 | a | 3 | 3.0 | 8, 0.993, 9 | 25.0% | 9 | 100.0% |"]
    assert "No unseen target" in hard_targets_markdown(hard_targets(_lookalike_data(), ["il1"], below=0.2), below=0.2)
