"""The `rdlnav` command end to end on a tiny world."""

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
