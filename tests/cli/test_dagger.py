"""`rdlnav dagger`: the flags become one DaggerCfg; a line per round, or JSON."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

import rdlnav.learning.dagger as dagger
from rdlnav.cli import main

ROW = {
    "round": 0,
    "model_id": "rdl-1",
    "frames_added": 0,
    "driven_steps": 0,
    "takeover_share": None,
    "wall_s": 1.0,
    "val": {"falling": 2, "too_near_wall": 3, "lost_trajectory": 0, "too_far_wall": 5,
            "runs": [{}], "steps": 9},
}


@pytest.fixture
def loops(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """The configs and keyword arguments `run_dagger` was called with, instead of a loop."""
    seen: list[Any] = []

    def fake(cfg: Any, **kw: Any) -> list[dict]:
        seen.append((cfg, kw))
        kw["on_round"](ROW)
        return [ROW]

    monkeypatch.setattr(dagger, "run_dagger", fake)
    return seen


def test_flags_become_the_config(loops: list[Any], tmp_path: Path, capsys) -> None:  # noqa: ANN001
    argv = ["dagger", "--controller", "mlp-lstm", "--rounds", "2", "--frames-per-round", "50"]
    argv += ["--mode", "all", "--seed", "3", "--db", str(tmp_path / "d.db"), "--json"]
    assert main(argv) == 0
    ((cfg, kw),) = loops
    assert (cfg.controller, cfg.rounds, cfg.frames_per_round, cfg.mode, cfg.seed) == (
        "mlp-lstm", 2, 50, "all", 3
    )
    assert cfg.episode_steps == 470 and kw["demos"] == "tag=demo" and kw["base_model"] is None
    out = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert out["config"]["run_tag"] == "dagger:mlp-lstm-all-s3" and out["rounds"] == [ROW]


def test_a_line_per_round_and_bad_flags(loops: list[Any], capsys) -> None:  # noqa: ANN001
    assert main(["dagger", "--rounds", "1"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("round 0: rdl-1") and "falls 2, too near 3" in line
    with pytest.raises(SystemExit):
        main(["dagger", "--mode", "sometimes"])
    with pytest.raises(SystemExit):
        main(["dagger", "--rounds", "0"])


def test_worlds_flags_give_the_drive_and_validation_worlds(loops: list[Any]) -> None:
    argv = ["dagger", "--worlds", "train,gen:201,gen:202", "--val-worlds", "train,gen:211"]
    assert main([*argv, "--val-starts", "1,4"]) == 0
    ((cfg, _),) = loops
    assert cfg.drive_worlds == ("train", "gen:201", "gen:202")
    assert (cfg.val_worlds, cfg.val_starts) == (("train", "gen:211"), (1, 4))
    with pytest.raises(SystemExit):
        main(["dagger", "--worlds", "train,,gen:1"])
    with pytest.raises(SystemExit):
        main(["dagger", "--val-starts", "1,x"])
    with pytest.raises(SystemExit):  # one or the other
        main(["dagger", "--world", "train", "--worlds", "train,gen:1"])
