import os

os.environ.setdefault("PYGLET_HEADLESS", "true")
os.environ.setdefault("PIPELINE_THREADS", "1")

import torch  # noqa: E402

torch.set_num_threads(1)


# A test's one-line account of what it saw (`record_property("summary", ...)`), printed after the
# run: pytest-xdist's workers cannot print to the terminal, their reports reach this process.
_SUMMARIES: list[str] = []


def pytest_runtest_logreport(report):
    if report.when == "call":
        _SUMMARIES.extend(str(v) for k, v in report.user_properties if k == "summary")


def pytest_terminal_summary(terminalreporter):
    for line in _SUMMARIES:
        terminalreporter.write_line(line)
