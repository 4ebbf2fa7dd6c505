"""End to end in a real headless Chromium: drive with the keyboard and record an episode."""

from __future__ import annotations

import math
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from playwright.sync_api import Page

from rdlnav.control import COMMANDS
from rdlnav.sim import SimCfg
from tests.conftest import db_rows, get_json, start_server, write_world
from tests.e2e.browser import chromium

LEFT = max(COMMANDS.values)  # the heading change, in degrees, of a control step with Left held
# On a loaded 2-core machine the headless browser's timers run late: its 0.25 s heartbeats came
# 0.6 to 2.7 s apart (the tab's own timestamps say so), and a 1 s dead-man stopped drive after
# drive. What is tested here is the keyboard, not the dead-man (tests/api tests that), so
# the server allows a long silence, and a drive that is stopped all the same starts over.
DEADMAN_S = 30
_ATTEMPTS = 3  # drives the dead-man may stop before the test gives up


@pytest.fixture
def server(tmp_path: Path, db_url: str) -> Iterator[tuple[str, str]]:
    proc, base = start_server(
        db=db_url,
        world=write_world(tmp_path),
        home=tmp_path,
        args=["--deadman-s", str(DEADMAN_S)],
    )
    yield base, db_url
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:  # a loaded machine: it must not outlive the test
        proc.kill()
        proc.wait(timeout=20)


class _DeadMan(AssertionError):
    """The dead-man stopped driving: a starved browser sent nothing for DEADMAN_S seconds."""


class _StateLog:
    """`/api/state` read every 30 ms on a thread: what the simulation did, in its own time.

    Under load the browser's key events reach the server late and the simulation lags the wall
    clock, so a hold is measured here, in simulated seconds, rather than by the test's clock.
    """

    def __init__(self, base: str) -> None:
        self._url = f"{base}/api/state"
        self.samples: list[dict] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="state-log", daemon=True)

    def __enter__(self) -> _StateLog:
        self._thread.start()
        self.wait(lambda s: True, "a first state", driving=False)
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=20)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.samples.append(get_json(self._url))
            self._stop.wait(0.03)

    def wait(
        self, ready: Callable[[dict], bool], what: str, *, since: int = 0, driving: bool = True
    ) -> int:
        """The index of the first sample from `since` on that is `ready` (waits for it).

        driving: the robot is meant to be driving meanwhile; a sample that shows it stopped
        fails at once.
        """
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            for i in range(since, len(self.samples)):
                s = self.samples[i]
                if driving and not s["driving"]:
                    raise _DeadMan(f"driving stopped at simulated {s['t']:.2f} s ({what})")
                if ready(s):
                    return i
            since = max(since, len(self.samples))
            assert self._thread.is_alive(), "the state log stopped"
            time.sleep(0.01)
        last = self.samples[-1]
        raise AssertionError(
            f"no {what} within 60 s (last: simulated {last['t']:.2f} s, keys {last['keys']})"
        )

    def turn(self, first: int, last: int) -> float:
        """The robot's heading change from sample `first` to `last`, unwrapped, in degrees."""
        window = self.samples[first : last + 1]
        gap = max(b["t"] - a["t"] for a, b in pairwise(window))
        # Within 1.5 s the robot turns under 180 degrees, so unwrapping cannot miss a turn.
        assert gap < 1.5, f"the state log missed {gap:.2f} s of simulated time"
        yaws = np.unwrap(np.radians([s["pose"]["yaw"] for s in window]))
        return math.degrees(yaws[-1] - yaws[0])


def _yaw(base: str) -> float:
    return get_json(f"{base}/api/state")["pose"]["yaw"]


def _angle(a: float, b: float) -> float:
    """Absolute difference of two headings in degrees, in [0, 180]."""
    return abs((a - b + 180) % 360 - 180)


def _hud_yaw(page: Page) -> float:
    return float(page.inner_text("#hud-yaw").rstrip("°"))


def _holding_left(s: dict) -> bool:
    return s["keys"] == ["left"] and s["driving"]


def _hold_left(page: Page, log: _StateLog) -> tuple[int, int]:
    """Hold Left for one simulated second; the samples just before it took effect and at 1 s."""
    page.keyboard.down("ArrowLeft")
    page.wait_for_selector('kbd[data-key="left"].lit')
    first = log.wait(_holding_left, "Left held")  # sample 0 was read before the key went down
    t0 = log.samples[first - 1]["t"]
    held = log.wait(
        lambda s: s["keys"] != ["left"] or s["t"] >= t0 + 1.0, "a second of Left", since=first
    )
    page.keyboard.up("ArrowLeft")
    assert _holding_left(log.samples[held]), "Left was let go early"
    return first - 1, held


def _check_turn(log: _StateLog, before: int, held: int) -> None:
    """The robot turned left by Left's command for each control step Left was held."""
    b, f, h = log.samples[before], log.samples[before + 1], log.samples[held]
    period = b["control_period_s"]
    # The key took effect between samples b and f; a step begun with it held turns LEFT
    # degrees within a fraction of the period, and the step in progress when it went down
    # is turned as well, from that step's start.
    least = LEFT * math.floor((h["t"] - f["t"]) / period) - 5
    most = LEFT * (math.floor((h["t"] - b["t"]) / period) + 2) + 5
    turned = log.turn(before, held)
    assert least < turned < most, (
        f"holding Left for {h['t'] - b['t']:.2f} simulated s turned the robot {turned:.1f} deg"
        f" (expected {least}..{most})"
    )


def _drive(page: Page) -> None:
    """Start driving with Up (no click first: keys work once the page has loaded)."""
    page.keyboard.press("ArrowUp")
    page.wait_for_function("document.querySelector('#hud-driving').textContent === 'driving'")


def _turn_left(page: Page, base: str) -> None:
    """Hold Left for a simulated second, then pause: the robot turned, and the HUD shows it."""
    with _StateLog(base) as log:
        hud0 = _hud_yaw(page)
        before, held = _hold_left(page, log)
        _check_turn(log, before, held)
        released = log.wait(lambda s: not s["keys"], "Left let go", since=held)
        t_up = log.samples[released]["t"]
        # The turn in progress ends; the robot goes straight.
        log.wait(lambda s: s["t"] >= t_up + 0.6, "the turn's end", since=released)
        page.keyboard.press("Space")  # pause, so that the HUD and the API show one heading
        page.wait_for_function("document.querySelector('#hud-driving').textContent === 'paused'")
        page.wait_for_timeout(300)
        api_yaw, shown = _yaw(base), _hud_yaw(page)
        paused = log.wait(lambda s: not s["driving"], "the pause", since=released, driving=False)
        turned = log.turn(before, paused)
    assert _angle(shown, hud0 + turned) < 5, (
        f"the HUD shows the new heading ({shown:.1f}, from {hud0:.1f} turned {turned:.1f})"
    )
    assert _angle(shown, api_yaw) < 5, "the HUD and /api/state agree"


def _record(page: Page, base: str) -> tuple[int, int]:
    """Enter, six control steps of the robot's time, Enter: the episode and the steps driven."""
    _drive(page)
    page.fill("#operator", "e2e")
    page.focus("body")
    page.evaluate("document.activeElement.blur()")
    steps = get_json(f"{base}/api/state")["steps"]
    page.keyboard.press("Enter")
    page.wait_for_function("document.querySelector('#hud-recording').textContent !== 'off'")
    episode = get_json(f"{base}/api/state")["recording"]
    deadline, restarts = time.monotonic() + 120, 0
    while (state := get_json(f"{base}/api/state"))["episode_frames"] < 6:
        assert time.monotonic() < deadline, "the recording got no frames"
        if not state["driving"]:  # the dead-man (see below); the recording goes on
            restarts += 1
            assert restarts <= _ATTEMPTS, "the dead-man kept stopping the robot"
            _drive(page)
        time.sleep(0.05)
    page.keyboard.press("Enter")
    page.wait_for_function("document.querySelector('#hud-recording').textContent === 'off'")
    steps = get_json(f"{base}/api/state")["steps"] - steps
    page.wait_for_function(
        f"[...document.querySelectorAll('#episodes tr td:first-child')]"
        f".some(td => td.textContent === '{episode}')"
    )
    return episode, steps


def test_hold_left_turns_and_enter_records(server: tuple[str, str]) -> None:
    base, db = server
    with chromium() as browser:
        page = browser.new_page(viewport={"width": 1400, "height": 850})
        page.goto(base + "/", wait_until="load")  # the page and its 3D view have loaded
        page.wait_for_function("document.querySelector('#seat').textContent === 'you drive'")
        # A CPU-only browser stalls for a moment while the 3D view compiles its shaders; let
        # it settle first. Should it stall past the dead-man later, the drive starts over.
        page.frame_locator("#viser").get_by_text("Connected").wait_for(timeout=30_000)
        page.wait_for_timeout(2000)
        for attempt in range(1, _ATTEMPTS + 1):
            _drive(page)
            try:
                _turn_left(page, base)
                break
            except _DeadMan:
                page.keyboard.up("ArrowLeft")
                if attempt == _ATTEMPTS:
                    raise
        episode, steps = _record(page, base)
    frames = db_rows(
        db,
        'select "index", t, reset, falling, lost_trajectory from frame'
        ' where episode_id = :e order by "index"',
        e=episode,
    )
    [(operator, status, period)] = db_rows(
        db, "select operator, status, control_period_s from episode where id = :e", e=episode
    )
    assert operator == "e2e" and status == "complete"
    # One frame per control step driven between the two Enters, none skipped or doubled.
    assert 6 <= len(frames) <= steps
    assert [i for i, *_ in frames] == list(range(len(frames)))
    _check_spacing(frames, period)


def _check_spacing(frames: list[tuple], period: float) -> None:
    """Frames are one control period apart, except across the supervisor's reset.

    A step that ends in a fall or a lost trajectory is recorded with its failure, and the
    robot is put back on the route and left to settle (SimCfg.settle_s) before the next step
    starts; that step's frame is marked `reset`. Wherever the robot drove off during the
    recording, the recording must say so this way and in no other.
    """
    settle = SimCfg().settle_s
    for (i, t0, was_reset, fell, lost), (_, t1, reset, _, _) in pairwise(frames):
        gap, failed = t1 - t0, (fell or lost) and not was_reset  # a reset frame starts a step
        if reset:
            assert failed, f"frame {i + 1} is a reset, but frame {i} records no failure"
            assert math.isclose(gap, settle, abs_tol=1e-6), (
                f"frames {i} and {i + 1} across a reset are {gap:.3f} s apart (settle {settle} s)"
            )
        else:
            assert not failed, f"frame {i} records a failure, and no reset follows"
            assert math.isclose(gap, period, abs_tol=1e-6), (
                f"frames {i} and {i + 1} are {gap:.3f} s apart (control period {period} s)"
            )
