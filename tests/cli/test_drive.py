"""`rdlnav run` and `rdlnav collect` end to end on a tiny world."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rdlnav.cli import main
from rdlnav.sim import FAILURE_KEYS
from tests.conftest import db_rows


def test_run_json(tiny_world_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["run", "--world", str(tiny_world_path), "--steps", "12", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(out) == {"steps", "distance_m", "sim_s", "wall_s", "failures"}
    assert tuple(out["failures"]) == FAILURE_KEYS
    assert out["steps"] == 12 and out["sim_s"] == pytest.approx(4.8)
    assert out["distance_m"] == pytest.approx(4.8 * 0.4, rel=0.25)


def test_collect_json(tiny_world_path: Path, db_url: str, capsys: pytest.CaptureFixture) -> None:
    db = db_url
    assert (
        main(
            [
                "collect",
                "--world",
                str(tiny_world_path),
                "--driver",
                "random",
                "--steps",
                "10",
                "--episode-steps",
                "4",
                "--db",
                str(db),
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["db"] == str(db)
    assert [e["frames"] for e in out["episodes"]] == [4, 4, 2]


def test_collect_clean_labels_keep_what_was_applied(
    tiny_world_path: Path, db_url: str, capsys: pytest.CaptureFixture
) -> None:
    db = db_url
    assert (
        main(
            [
                "collect",
                "--world",
                str(tiny_world_path),
                "--noise",
                "1",
                "--label",
                "clean",
                "--steps",
                "80",
                "--db",
                str(db),
                "--json",
            ]
        )
        == 0
    )
    rows = db_rows(db, "select command, applied from frame")
    differ = [(cmd, applied) for cmd, applied in rows if applied is not None]
    assert differ, "the noise changed some applied commands"
    assert all(cmd != applied for cmd, applied in differ)
    assert {cmd for cmd, _ in rows} <= {-20.0, 0.0, 30.0}


def test_run_prints_the_failure_table(
    tiny_world_path: Path, capsys: pytest.CaptureFixture
) -> None:
    assert main(["run", "--world", str(tiny_world_path), "--steps", "5"]) == 0
    captured = capsys.readouterr()
    out = captured.out.splitlines()
    assert out[0].startswith("5 steps, ") and out[0].endswith("x real time)")
    assert out[1].split() == ["failure", "count", "per", "100", "steps"]
    assert [line.split()[0] for line in out[2:]] == list(FAILURE_KEYS)
    assert "run: 5/5 steps (100%)" in captured.err


def test_collect_says_where_it_recorded(
    tiny_world_path: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    db = tmp_path / "c.db"
    argv = ["collect", "--world", str(tiny_world_path), "--steps", "6", "--db", str(db)]
    assert main([*argv, "--episode-steps", "3", "--tag", "a", "--tag", "b"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"recorded 6 frames in 2 episode(s) into {db}"
    assert [line.split()[0] for line in out[2:]] == list(FAILURE_KEYS)
    rows = db_rows(db, "select driver, tags from episode")
    assert [(d, json.loads(t)) for d, t in rows] == [("expert", ["a", "b"])] * 2
