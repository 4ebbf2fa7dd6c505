"""`rdlnav train`: the flags become one TrainCfg; progress on stderr, the model on stdout."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

import rdlnav.learning
from rdlnav.cli import main


@pytest.fixture
def trained(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """The configs `train` was called with, instead of training."""
    seen: list[Any] = []

    def fake_train(cfg: Any, *, engine: Any, models_dir: Path, progress: Any) -> SimpleNamespace:
        seen.append(cfg)
        progress({"log": "loaded 3 episodes"})
        progress({"phase": "rdl", "epoch": 2, "epochs": 5, "loss": 0.25, "val_loss": 0.5})
        return SimpleNamespace(id="rdl-1", kind=cfg.controller, path="/m/rdl-1", metrics={"a": 1})

    monkeypatch.setattr(rdlnav.learning, "train", fake_train)
    return seen


def test_flags_become_the_config(
    trained: list[Any], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    argv = ["train", "--controller", "mlp-lstm", "--db", str(tmp_path / "t.db")]
    argv += ["--episodes", "tag=demo", "--ae-episodes", "world=train", "--seed", "4"]
    argv += ["--epochs", "3", "--ae-epochs", "2", "--mode", "snap", "--json"]
    assert main(argv) == 0
    (cfg,) = trained
    assert (cfg.controller, cfg.episodes, cfg.autoencoder_episodes) == (
        "mlp-lstm",
        "tag=demo",
        "world=train",
    )
    assert (cfg.seed, cfg.output_mode, cfg.autoencoder_id) == (4, "snap", None)
    assert cfg.rdl.epochs == cfg.mlp_lstm.epochs == 3 and cfg.autoencoder.epochs == 2
    captured = capsys.readouterr()
    assert json.loads(captured.out.splitlines()[-1]) == {
        "model_id": "rdl-1",
        "controller": "mlp-lstm",
        "path": "/m/rdl-1",
        "metrics": {"a": 1},
    }
    assert captured.err.splitlines() == [
        "train: loaded 3 episodes",
        "train: rdl epoch 2/5: loss 0.25, val 0.5",
    ]


def test_defaults_are_the_configs(
    trained: list[Any], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    from rdlnav.learning import TrainCfg

    assert main(["train", "--controller", "sdl", "--db", str(tmp_path / "t.db")]) == 0
    assert trained == [TrainCfg(controller="sdl")]
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "model rdl-1 (sdl) saved in /m/rdl-1"
    assert out[1].split() == ["a", "1"]
