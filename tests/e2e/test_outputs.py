"""The comparison the end-to-end tests rely on: what it masks as the clock, and what it does not."""

from tests.e2e.outputs import HOW_IT_RAN, _markdown, masked


def test_a_column_in_seconds_is_masked_and_the_others_are_kept():
    a = "| scene | states | build (s) |\n|---|---|---|\n| grid_a | 68 | 0.1 |\n\nEvaluation: 8 s in all.\nok\n"
    b = "| scene | states | build (s) |\n|---|---|---|\n| grid_a | 68 | 0.2 |\n\nEvaluation: 5 s in all.\nok\n"
    assert _markdown(a) == _markdown(b)
    # a changed state count, or a changed line that states no time, is still a difference
    assert _markdown(a) != _markdown(a.replace("| 68 |", "| 69 |"))
    assert _markdown(a) != _markdown(a.replace("ok", "ko"))


def test_what_counts_as_how_a_run_went():
    for name in ("wall_seconds", "build (s)", "wall time per phase, mean over seeds (s)", "resumed", "fps"):
        assert HOW_IT_RAN.search(name), name
    for name in ("steps", "success", "closest approach (m)", "states", "resumed_from"):
        assert not HOW_IT_RAN.search(name), name
    assert masked({"steps": 3, "wall_seconds": 1.0, "curve": [{"steps": 0, "elapsed": 2}]}) == \
        {"steps": 3, "curve": [{"steps": 0}]}
