"""Progress lines: at most one per interval, and always the last."""

from __future__ import annotations

import pytest

from rdlnav.cli.progress import Progress


def test_quiet_between_intervals_then_the_end(capsys: pytest.CaptureFixture) -> None:
    progress = Progress("collect", 10, every_s=3600)
    progress.update(3)
    assert capsys.readouterr().err == ""
    progress.update(10)
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("collect: 10/10 steps (100%), ") and line.endswith(" 0 s left")


def test_every_update_once_the_interval_is_zero(capsys: pytest.CaptureFixture) -> None:
    progress = Progress("run", 4, every_s=0)
    progress.update(1)
    progress.update(2)
    assert [line.split(",")[0] for line in capsys.readouterr().err.splitlines()] == [
        "run: 1/4 steps (25%)",
        "run: 2/4 steps (50%)",
    ]
