"""The DAgger loop: takeovers recorded as the drive page records them, and a loop that gives the
same numbers for the same seed."""

from __future__ import annotations

from pathlib import Path

import pytest
from sqlmodel import Session, select

from rdlnav.control import TakeoverCfg
from rdlnav.data import Episode, Recorder, make_engine
from rdlnav.learning.dagger import DaggerCfg, run_dagger
from rdlnav.learning.dagger_drive import drive_watched
from rdlnav.learning.dataset import effective_labels
from tests.conftest import record_demos, write_world


class _WallHugger:
    """A model that keeps turning into the wall."""

    name = "hugger"

    def reset(self) -> None:
        pass

    def act(self, obs: object) -> float:
        return -20.0


def test_each_takeover_is_an_episode_of_the_experts_commands(tiny_world, tmp_path: Path) -> None:  # noqa: ANN001
    engine = make_engine(tmp_path / "d.db")
    out = drive_watched(
        tiny_world,
        _WallHugger,
        recorder=Recorder(engine),
        steps=80,
        episode_steps=40,
        starts=[0, 1],
        mode="gated",
        model_name="model:hugger",
        run_tag="dagger:t",
        takeover=TakeoverCfg(),
    )
    assert out.takeovers >= 2 and out.steps == 80 and 0 < out.expert_steps < 80
    with Session(engine) as s:
        eps = s.exec(select(Episode).order_by(Episode.id)).all()
        assert [e.id for e in eps] == out.episode_ids and len(eps) == out.takeovers
        assert {e.driver for e in eps} == {"expert"}
        assert all(e.tags == ["intervention", "model:hugger", "dagger:t"] for e in eps)
        assert sum(e.frames for e in eps) == out.frames == out.expert_steps
        _, commands, _ = effective_labels(s, eps[0].id)
    assert set(commands.tolist()) <= {-20.0, 0.0, 30.0} and 30.0 in commands


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("dagger")
    world = write_world(folder)
    record_demos(folder / "d.db", world)
    return folder, world


def test_plain_dagger_adds_every_frame_and_the_same_seed_gives_the_same_numbers(demos) -> None:  # noqa: ANN001
    folder, _ = demos
    cfg = DaggerCfg(
        controller="mlp", rounds=1, frames_per_round=30, episode_steps=15, mode="all",
        world="tiny", epochs=2, val_starts=(1,), val_steps=20, run="t",
    )
    runs = [
        run_dagger(cfg, db=folder / "d.db", models_dir=folder / "m", worlds_dir=folder)
        for _ in range(2)
    ]
    for rows in runs:
        assert [r["round"] for r in rows] == [0, 1]
        assert rows[1]["frames_added"] == rows[1]["driven_steps"] == 30
        assert rows[1]["model_id"] != rows[0]["model_id"]
    drop = ("model_id", "wall_s")
    a, b = ([{k: v for k, v in r.items() if k not in drop} for r in rows] for rows in runs)
    assert a == b
    with Session(make_engine(folder / "d.db")) as s:
        tagged = [e for e in s.exec(select(Episode)).all() if "dagger:t" in (e.tags or [])]
    assert len(tagged) == 4 and all(e.tags[0] == "relabelled" for e in tagged)


def test_rounds_drive_the_drive_worlds_in_turn_and_validate_on_every_validation_world(
    demos,  # noqa: ANN001
) -> None:
    from tests.conftest import TINY_WORLD

    folder, _ = demos
    (folder / "other.toml").write_text(
        TINY_WORLD.format(extra_terrain="").replace('name = "tiny"', 'name = "other"')
    )
    cfg = DaggerCfg(
        controller="mlp", rounds=3, frames_per_round=15, episode_steps=15, mode="all",
        world="tiny", more_worlds=("other",), val_worlds=("other", "tiny"), epochs=1,
        val_starts=(0, 1), val_steps=10, run="turns",
    )
    rows = run_dagger(cfg, db=folder / "d.db", models_dir=folder / "m", worlds_dir=folder)
    assert [r["world"] for r in rows] == [None, "tiny", "other", "tiny"]
    for row in rows:
        val = row["val"]
        assert [(r["world"], r["start"]) for r in val["runs"]] == [
            ("other", 0), ("other", 1), ("tiny", 0), ("tiny", 1)
        ]
        for key in ("falling", "too_near_wall", "lost_trajectory", "too_far_wall"):
            assert val[key] == sum(r[key] for r in val["runs"])
    with Session(make_engine(folder / "d.db")) as s:
        worlds = [e.world for e in s.exec(select(Episode).order_by(Episode.id)).all()
                  if "dagger:turns" in (e.tags or [])]
    assert worlds == ["tiny", "other", "tiny"]


def test_a_base_model_of_another_kind_is_refused(demos) -> None:  # noqa: ANN001
    from rdlnav.learning import ModelError, TrainCfg, train

    folder, _ = demos
    engine = make_engine(folder / "d.db")
    other = train(
        TrainCfg.from_params({"controller": "mlp", "episodes": "tag=demo", "epochs": 1}),
        engine=engine,
        models_dir=folder / "m",
    )
    with pytest.raises(ModelError, match="not rdl"):
        run_dagger(
            DaggerCfg(controller="rdl", world="tiny"),
            db=folder / "d.db",
            models_dir=folder / "m",
            worlds_dir=folder,
            base_model=other.id,
        )


def _val(falls: int, far: int, *, near: int = 0, lost: int = 0, steps: int = 100) -> dict:
    run = {"falling": falls, "too_near_wall": near, "lost_trajectory": lost, "too_far_wall": far}
    return {"runs": [run], "steps": steps, **run}


def test_the_loops_model_is_its_round_that_validated_best() -> None:
    from rdlnav.learning.dagger import chosen_round, val_score

    # 10 steps of 100 outside the band cost as much as one fall.
    assert val_score(_val(1, 0)) == val_score(_val(0, 5, near=5)) == 1.0
    assert val_score(_val(0, 0, lost=2)) == 2.0
    rounds = [
        {"round": 0, "val": _val(0, 0)},  # round 0 is the starting model, never the result
        {"round": 1, "val": _val(0, 30)},
        {"round": 2, "val": _val(1, 0)},
        {"round": 3, "val": _val(0, 90)},
    ]
    assert chosen_round(rounds) == 2  # 1.0 against round 1's 3.0 and round 3's 9.0
    rounds[1]["val"] = _val(1, 0)
    assert chosen_round(rounds) == 1  # equal scores: the earlier round, with fewer frames
    assert chosen_round(rounds[:1]) == 0
