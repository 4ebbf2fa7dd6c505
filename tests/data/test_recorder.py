"""The recorder: frames round-trip, and a killed collect leaves a sound database."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
from sqlalchemy.exc import DBAPIError
from sqlmodel import Session, select

from rdlnav.control import ExpertController, rollout
from rdlnav.data import Episode, Frame, Recorder, make_engine, mark_interrupted
from rdlnav.sim import Simulation
from tests.conftest import assert_intact, db_rows


def test_frames_round_trip(tiny_world, db_url: str) -> None:  # noqa: ANN001
    engine = make_engine(db_url)
    sim = Simulation(tiny_world)
    rec = Recorder(engine)
    ep_id = rec.start(world="tiny", driver="expert", control_period_s=0.4, tags=["t"])
    seen = []
    rollout(
        sim,
        ExpertController(tiny_world),
        steps=6,
        on_step=lambda o, c: (rec.add(o, c), seen.append((o, c))),
    )
    assert rec.stop() == 6
    with Session(engine) as s:
        ep = s.get(Episode, ep_id)
        frames = s.exec(select(Frame).where(Frame.episode_id == ep_id).order_by(Frame.index)).all()
    assert ep.status == "complete" and ep.frames == 6 and ep.tags == ["t"]
    assert [f.index for f in frames] == list(range(6))
    for f, (obs, cmd) in zip(frames, seen, strict=True):
        assert f.command == cmd
        depth = cv2.imdecode(np.frombuffer(f.depth_png, np.uint8), cv2.IMREAD_UNCHANGED)
        assert depth.dtype == np.uint16
        assert np.abs(depth / 1000.0 - obs.depth).max() < 0.0006
        assert np.array_equal(np.frombuffer(f.grid, "<f4"), obs.features.depth_grid)
        assert np.array_equal(np.frombuffer(f.expert, "<f4"), obs.features.expert)
    sim.close()


def test_collect_killed_keeps_committed_frames(tiny_world_path: Path, db_url: str) -> None:
    db = db_url
    cmd = [
        sys.executable,
        "-m",
        "rdlnav.cli",
        "collect",
        "--world",
        str(tiny_world_path),
        "--steps",
        "100000",
        "--db",
        db,
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    frames = 0
    while time.monotonic() < deadline and frames < 20:
        time.sleep(0.5)
        try:
            [(frames,)] = db_rows(db, "select coalesce(sum(frames), 0) from episode")
        except DBAPIError:  # the schema is not there yet
            pass
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert frames >= 20, "collect did not commit frames while running"
    engine = make_engine(db)
    assert mark_interrupted(engine) == [1]
    assert_intact(db)
    idx = [r[0] for r in db_rows(db, 'select "index" from frame where episode_id = 1 order by 1')]
    [(status, count)] = db_rows(db, "select status, frames from episode where id = 1")
    assert status == "interrupted"
    assert idx == list(range(len(idx))) and count == len(idx) >= frames
