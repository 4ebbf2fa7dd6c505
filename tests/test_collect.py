"""Headless drives split into episodes: start poses, recording, clean labels, progress."""

from __future__ import annotations

from pathlib import Path

from sqlmodel import Session, select

from rdlnav.collect import drive_episodes
from rdlnav.control import ExpertCfg, ExpertController
from rdlnav.data import Episode, Frame, Recorder, make_engine
from rdlnav.world import BuiltWorld


def test_unrecorded_episodes_count_steps_and_report_progress(tiny_world: BuiltWorld) -> None:
    seen: list[int] = []
    out = drive_episodes(
        tiny_world,
        lambda k: ExpertController(tiny_world, seed=k),
        steps=25,
        episode_steps=10,
        on_step=seen.append,
    )
    assert out.episodes == [{"steps": 10}, {"steps": 10}, {"steps": 5}]
    assert out.totals.steps == 25 and seen == list(range(1, 26))


def test_clean_labels_record_the_intention_beside_the_applied_command(
    tiny_world: BuiltWorld, tmp_path: Path
) -> None:
    engine = make_engine(tmp_path / "c.db")
    out = drive_episodes(
        tiny_world,
        lambda k: ExpertController(tiny_world, ExpertCfg(noise=0.8), seed=k),
        steps=30,
        episode_steps=15,
        start=1,
        recorder=Recorder(engine),
        episode_info={"world": "tiny", "driver": "expert", "tags": ["demo"]},
        clean_labels=True,
    )
    assert [e["frames"] for e in out.episodes] == [15, 15]
    with Session(engine) as s:
        assert [e.id for e in s.exec(select(Episode)).all()] == [e["id"] for e in out.episodes]
        frames = s.exec(select(Frame)).all()
    assert len(frames) == 30
    noisy = [f for f in frames if f.applied is not None]  # stored where it differs from the label
    assert noisy and all(f.applied != f.command for f in noisy), "the noise steers, not the label"
