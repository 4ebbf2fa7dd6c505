"""Progress lines: at most one per interval, and always the last."""

from __future__ import annotations

import io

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


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_terminal_gets_a_bar_with_rate_and_time_left() -> None:
    out = _Terminal()
    progress = Progress("collect", 50, stream=out)
    assert progress.bar
    for done in range(0, 51, 10):
        progress.update(done, note="loss 0.5")
    text = out.getvalue()
    assert "collect" in text and "50/50" in text and "steps/s" in text
    assert "<" in text, "tqdm shows elapsed<remaining"
    assert "loss 0.5" in text
    assert not progress.bar, "the bar ends with the work"


def test_lines_above_the_bar_and_without_one() -> None:
    term, plain = _Terminal(), io.StringIO()
    Progress("eval", 2, unit="runs", stream=term).write("eval: run 0 ...")
    Progress("eval", 2, unit="runs", stream=plain).write("eval: run 0 ...")
    assert "eval: run 0 ..." in term.getvalue()
    assert plain.getvalue() == "eval: run 0 ...\n"


def test_a_pipe_keeps_plain_lines_with_the_unit() -> None:
    out = io.StringIO()
    Progress("train", 4, unit="epochs", every_s=0, stream=out).update(2, note="loss 1")
    assert out.getvalue().startswith("train: 2/4 epochs (50%), ")
    assert out.getvalue().rstrip().endswith("s left, loss 1")


def test_stage_bars_draw_a_bar_per_stage_on_a_terminal() -> None:
    from rdlnav.cli.progress import StageBars

    term = _Terminal()
    bars = StageBars("reproduce", stream=term)
    bars.log("eval: 4 runs of 10 steps on test")
    for done in range(1, 5):
        bars.count("eval", done, 4, "runs")
    bars.count("dagger", 1, 2, "loops")
    bars.log("dagger: rdl seed 0: +40 frames in 1 rounds")
    bars.close()
    text = term.getvalue()
    assert "reproduce: eval: 4 runs of 10 steps on test" in text
    assert "reproduce eval" in text and "4/4" in text and "runs/s" in text
    assert "reproduce dagger" in text and "1/2" in text and "loops" in text
    assert "reproduce: dagger: rdl seed 0" in text
    assert "runs done" not in text, "on a terminal the bar replaces the count lines"


def test_stage_bars_without_a_terminal_keep_plain_lines() -> None:
    from rdlnav.cli.progress import StageBars

    out = io.StringIO()
    bars = StageBars("reproduce", stream=out)
    bars.log("train: 5 controllers x 2 seeds")
    bars.count("eval", 1, 3, "runs")
    assert out.getvalue().splitlines() == [
        "reproduce: train: 5 controllers x 2 seeds",
        "reproduce: eval: 1/3 runs done",
    ]
