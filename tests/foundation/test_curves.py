"""The evaluation-vs-training-time data and figure, from the monitor records the evaluate stage carries."""

import numpy as np
import pandas as pd

from pipeline.nav import report as rp
from pipeline.nav.figures import plot_curves_vs_time


def _summary(schedule, seed, ratios):
    records = [{"frames": 100 * i, "seconds": 2.0 * i, "phase": 0, "algorithm": "drl", "train/ratio": r,
                "train/ratio/a": r, "train/ratio/b": r + 1, "unseen/ratio": 2 * r} for i, r in enumerate(ratios)]
    return {"schedule": schedule, "seed": seed,
            "train_quality": {"records": records, "random_walk": {"train/ratio": 40.0, "train/ratio/a": 39.0,
                                                                  "train/ratio/b": 41.0, "unseen/ratio": 45.0}}}


def test_curves_data_rows_and_random_walk(tmp_path):
    summaries = pd.DataFrame([_summary("drl1", 0, [30.0, 10.0, 2.0]), _summary("il1", 0, [30.0, 3.0, 1.5]),
                              {"schedule": "random", "seed": 0}])
    d = rp.curves_data(summaries)
    # per schedule and point: train mean + 2 scenes, unseen mean (no per-scene unseen keys given)
    assert len(d) == 2 * 3 * 4
    row = d[(d.schedule == "il1") & (d.probe == "train") & (d.scene == "b") & (d.frames == 200)].iloc[0]
    assert row.ratio == 2.5 and row.random_walk == 41.0 and row.seconds == 4.0
    assert set(d[d.probe == "unseen"].scene) == {"mean"} and (d[d.probe == "unseen"].random_walk == 45.0).all()
    plot_curves_vs_time(d, ["drl1", "il1"], 500, tmp_path / "c.png")
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"


def test_no_monitor_gives_empty_table_and_a_figure_that_says_so(tmp_path):
    d = rp.curves_data(pd.DataFrame([{"schedule": "drl1", "seed": 0, "train_quality": np.nan}]))
    assert len(d) == 0 and "ratio" in d.columns
    plot_curves_vs_time(d, ["drl1"], 500, tmp_path / "c.png")
    assert (tmp_path / "c.png").stat().st_size > 1000
