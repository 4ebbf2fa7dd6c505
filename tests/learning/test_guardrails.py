"""Training guardrails: data too small or one-sided, and results worse on validation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from sqlmodel import Session, select

from rdlnav.data import Episode, make_engine
from rdlnav.learning import EpisodeData, TrainCfg
from rdlnav.learning.guardrails import (
    NoEpisodes,
    check_data,
    check_result,
    summarise,
)
from rdlnav.learning.training import check_training_data
from tests.conftest import record_demos, write_world


def _episode(i: int, commands: list[float]) -> EpisodeData:
    n = len(commands)
    return EpisodeData(
        episode_id=i,
        features=np.zeros((n, 100), np.float32),
        commands=np.array(commands, np.float32),
        frame_index=np.arange(n),
    )


def _demo(i: int, frames: int = 470) -> EpisodeData:
    """A drive like the noisy expert's: mostly straight, turns both ways."""
    rng = np.random.default_rng(i)
    return _episode(i, list(rng.choice([-20.0, 0.0, 30.0], frames, p=[0.2, 0.6, 0.2])))


def _codes(findings: list) -> list[str]:
    return [f.code for f in findings]


def test_the_papers_amount_of_varied_data_raises_nothing() -> None:
    eps = [_demo(i) for i in range(12)]
    summary, findings = check_data(eps[:10], eps[10:], memory=True)
    assert findings == []
    assert summary.train_frames + summary.val_frames == 5640
    assert abs(sum(summary.command_share.values()) - 1) < 1e-9


def test_one_short_keyboard_run_and_one_validation_run_warn_with_advice() -> None:
    """The case of an 87-frame keyboard run far from the wall: straight nearly throughout."""
    train = [_episode(1, [0.0] * 80 + [30.0] * 7)]
    val = [_episode(2, [0.0] * 87)]
    summary, findings = check_data(train, val, memory=True)
    assert summary.train_frames == 87 and summary.val_episodes == 1
    codes = _codes(findings)
    assert codes[:3] == ["few_frames", "few_episodes", "few_validation"]
    assert "one_sided" in codes and "rare_command" in codes  # 92% straight, no right turn
    frames = findings[0]
    assert "174 frames" in frames.message and "5640" in frames.message
    assert "collect demonstrations with the expert" in frames.advice
    assert "5466 more frames" in frames.advice
    assert "labeler" in findings[2].advice


def test_memoryless_controllers_need_fewer_frames() -> None:
    eps = [_demo(i, 150) for i in range(10)]
    assert "few_frames" in _codes(check_data(eps[:8], eps[8:], memory=True)[1])
    assert "few_frames" not in _codes(check_data(eps[:8], eps[8:], memory=False)[1])


def test_no_validation_at_all() -> None:
    codes = _codes(check_data([_demo(1, 3000)], [], memory=True)[1])
    assert "no_validation" in codes and "few_validation" not in codes


def test_command_shares_snap_continuous_labels() -> None:
    s = summarise([_episode(1, [-19.0, -1.0, 2.0, 29.0])], [])
    assert s.command_share == {"-20": 0.25, "0": 0.5, "30": 0.25}


def test_a_result_far_worse_on_validation_warns() -> None:
    metrics = {"train_command_accuracy": 0.92, "val_command_accuracy": 0.31}
    rising = [(1, 300.0), (11, 200.0), (21, 250.0), (31, 320.0), (41, 400.0)]
    findings = check_result(metrics, rising)
    assert _codes(findings) == ["overfit", "val_loss_rising"]
    assert "31%" in findings[0].message and "92%" in findings[0].message
    assert "320" in findings[1].message and "400" in findings[1].message


def test_a_validation_loss_far_above_its_early_best_warns() -> None:
    """The shape of RDL on one 87-frame episode: lowest at epoch 11, then up and flat."""
    curve = [(1, 55.0), (11, 40.0), (101, 250.0), (201, 360.0), (301, 310.0), (401, 295.0)]
    curve += [(501, 300.0), (600, 298.0)]
    [finding] = check_result({"train_command_accuracy": 0.78, "val_command_accuracy": 0.9}, curve)
    assert finding.code == "val_loss_rose"
    assert "epoch 11 (40)" in finding.message and "7.5 times higher" in finding.message


def test_a_good_result_passes() -> None:
    metrics = {"train_command_accuracy": 0.80, "val_command_accuracy": 0.70}
    falling = [(1, 300.0), (11, 200.0), (21, 150.0), (31, 140.0), (41, 139.0)]
    assert check_result(metrics, falling) == []
    assert check_result({"train_command_accuracy": 0.9, "val_command_accuracy": None}) == []


def test_the_check_sees_what_training_would_and_honours_validation_marks(tmp_path: Path) -> None:
    db = tmp_path / "d.db"
    record_demos(db, write_world(tmp_path))
    engine = make_engine(db)
    out = check_training_data(TrainCfg(episodes="tag=demo"), engine=engine)
    assert (out["train_episodes"], out["val_episodes"]) == (1, 1)
    assert out["train_frames"] == 40 and "few_frames" in _codes_of(out)
    with Session(engine) as s:  # the random drive, marked as validation, is the one held out
        ep = s.get(Episode, 3)
        ep.split = "val"
        s.add(ep)
        s.commit()
    out = check_training_data(TrainCfg(), engine=engine)
    assert (out["train_episodes"], out["val_episodes"], out["val_frames"]) == (2, 1, 40)
    with Session(engine) as s:  # an episode recorded without a frame is left out
        s.add(Episode(world="tiny", driver="keyboard", control_period_s=0.4, status="complete"))
        s.commit()
    assert check_training_data(TrainCfg(), engine=engine)["train_episodes"] == 2
    with Session(engine) as s:  # every episode marked: nothing is left to train on
        for ep in s.exec(select(Episode)).all():
            ep.split = "val"
            s.add(ep)
        s.commit()
    out = check_training_data(TrainCfg(), engine=engine)
    assert _codes_of(out) == ["unusable"]
    assert "marked as validation" in out["warnings"][0]["message"]
    out = check_training_data(TrainCfg(episodes="tag=nothing"), engine=engine)
    assert out["train_frames"] == 0 and _codes_of(out) == ["no_episodes"]
    assert "training page" in out["warnings"][0]["advice"]


def test_no_episodes_speaks_to_cli_users_and_to_the_page() -> None:
    e = NoEpisodes("tag=nothing")
    assert "rdlnav collect" in str(e) and "--episodes" in str(e)
    page = e.page_text()
    assert "collect demonstrations with the expert on the training page" in page
    assert "drive page" in page and "--" not in page and "rdlnav" not in page


def _codes_of(out: dict) -> list[str]:
    return [w["code"] for w in out["warnings"]]


def test_a_trained_model_carries_its_warnings(tmp_path: Path) -> None:
    from rdlnav.learning import train

    db = tmp_path / "d.db"
    record_demos(db, write_world(tmp_path))
    events: list[dict] = []
    cfg = TrainCfg.from_params({"controller": "mlp", "episodes": "tag=demo", "epochs": 3})
    rec = train(cfg, engine=make_engine(db), models_dir=tmp_path / "m", progress=events.append)
    codes = [w["code"] for w in rec.metrics["warnings"]]
    assert codes[:2] == ["few_frames", "few_episodes"], codes
    logged = [e["warning"]["code"] for e in events if "warning" in e]
    assert logged == codes
    assert any(e.get("loss_unit") == "nats" for e in events)  # the MLP classifies
