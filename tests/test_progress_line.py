"""The search's progress line leaves no stale characters when it gets shorter."""

from __future__ import annotations

import io

from vhip_wbc.search.runner import Progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def _screen(text: str) -> str:
    """What a terminal shows of one line after ``text`` (carriage returns overwrite)."""
    cells: list[str] = []
    col = 0
    for ch in text:
        if ch == "\r":
            col = 0
        elif ch == "\n":
            break
        else:
            if col < len(cells):
                cells[col] = ch
            else:
                cells.append(ch)
            col += 1
    return "".join(cells).rstrip()


def test_shorter_line_overwrites_the_longer_one():
    stream = _Tty()
    p = Progress(True, stream)
    p.start -= 100.0  # 100 s elapsed: the first ETA is long
    p.update(1, 0, 30, 0, 4)  # "ETA 3000 s"
    p._last = 0.0  # no rate limit for the test
    p.update(30, 0, 1, 3, 4)  # "ETA 3 s"
    shown = _screen(stream.getvalue())
    assert shown.endswith("ETA 3 s"), shown
