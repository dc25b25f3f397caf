"""Progress off a terminal: lines, not carriage-return redraws, and not one per refresh."""

import io

from pipeline.common.progress import bar


class _Pipe(io.StringIO):
    def isatty(self) -> bool:
        return False


def test_off_a_terminal_a_bar_writes_few_plain_lines():
    out = _Pipe()
    b = bar(total=1000, desc="train", unit="frame", stream=out, log_interval_s=3600)
    for _ in range(100):
        b.update(10)
        b.set_postfix(loss=0.5)  # an explicit refresh each time: throttled all the same
    b.close()
    text = out.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert 1 <= len(lines) <= 3 and lines[-1].startswith("train: 100%"), lines


def test_on_a_terminal_it_is_plain_tqdm():
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    out = Tty()
    b = bar(total=10, stream=out)
    b.update(10)
    b.close()
    assert "\r" in out.getvalue()
