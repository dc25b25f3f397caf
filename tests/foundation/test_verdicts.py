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
