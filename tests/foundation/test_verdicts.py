"""Three-way verdicts of the study's claims from interval tables, by hand."""

import pandas as pd

from pipeline.report import claims, close_verdict, verdict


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
