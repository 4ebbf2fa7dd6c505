"""The drive page as a newcomer meets it, in a real headless Chromium: cameras that show the
robot as soon as a tab opens, a first screen that says what to do and offers something to
watch, a replay that says it is one and can be stopped, and a layout that fits the window."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, Page

from tests.conftest import get_json, record_demos, serving, start_server, write_world
from tests.e2e.browser import chromium

# The colour camera's pixels: how dark they are on average and how much they differ.
CAMERA_PIXELS = """() => {
  const c = document.getElementById("cam-rgb");
  const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
  let lo = 255, hi = 0, sum = 0;
  for (let i = 0; i < d.length; i += 4) {
    const v = (d[i] + d[i + 1] + d[i + 2]) / 3;
    lo = Math.min(lo, v); hi = Math.max(hi, v); sum += v;
  }
  return { mean: sum / (d.length / 4), spread: hi - lo };
}"""
SHOWS_PICTURE = (
    f"(() => {{ const p = ({CAMERA_PIXELS})(); return p.mean > 20 && p.spread > 60; }})()"
)


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A server on the tiny world with record_demos' three episodes, a fourth of REPLAY_FRAMES
    to replay, and no models."""
    home = tmp_path_factory.mktemp("drive-page")
    world, db = write_world(home), home / "drive.db"
    record_demos(db, world)
    _record_expert(db, world, REPLAY_FRAMES)
    proc, base = start_server(db=db, world=world, home=home)
    yield base
    proc.terminate()
    proc.wait(timeout=20)


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with chromium() as b:
        yield b


# The replayed episode: 48 s at the tiny world's 0.4 s period. On a loaded machine a starved
# browser took over 16 s (a 40-frame episode's length) from the replay's start to its Stop.
REPLAY_FRAMES = 120


def _record_expert(db: Path, world_path: Path, steps: int) -> None:
    from rdlnav.control import ExpertController, rollout
    from rdlnav.data import Recorder, make_engine
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    world = load_world(world_path)
    sim, rec = Simulation(world), Recorder(make_engine(db))
    rec.start(world="tiny", driver="expert", control_period_s=0.4, tags=["replay"])
    rollout(sim, ExpertController(world, seed=4), steps=steps, on_step=rec.add)
    rec.stop()
    sim.close()


def _open(browser: Browser, base: str, width: int = 1400, height: int = 850) -> Page:
    """The drive page in a fresh browser context (nothing remembered), loaded."""
    page = browser.new_context(viewport={"width": width, "height": height}).new_page()
    page.goto(base + "/", wait_until="load")
    return page


def _pause(base: str) -> None:
    get_json(f"{base}/api/control", "POST", {"action": "pause"})


def _hud(page: Page, cell: str, text: str, timeout: float = 10_000) -> None:
    page.wait_for_function(
        f"document.querySelector('#hud-{cell}').textContent === {json.dumps(text)}",
        timeout=timeout,
    )


def _moves(base: str, metres: float = 0.2, timeout: float = 20) -> None:
    """The robot travels `metres` from where it is now (in the simulation's own time)."""
    p0 = get_json(f"{base}/api/state")["pose"]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        p = get_json(f"{base}/api/state")["pose"]
        if ((p["x"] - p0["x"]) ** 2 + (p["y"] - p0["y"]) ** 2) ** 0.5 >= metres:
            return
        time.sleep(0.1)
    raise AssertionError(f"the robot did not move {metres} m in {timeout} s")


PICTURE_WAIT_MS = 10_000


def test_the_cameras_show_the_paused_robot_in_every_tab_at_once(
    server: str, browser: Browser
) -> None:
    # Paused, the simulation renders nothing new: a picture can only be the frame the server
    # hands each tab as it connects. The waits allow for a loaded machine; they time nothing.
    _pause(server)
    first = _open(browser, server)
    first.wait_for_function(SHOWS_PICTURE, timeout=PICTURE_WAIT_MS)
    first.wait_for_function("document.querySelector('#seat').textContent === 'you drive'")
    second = _open(browser, server)  # a watching tab, opened while nothing moves
    second.wait_for_function(SHOWS_PICTURE, timeout=PICTURE_WAIT_MS)
    assert second.inner_text("#seat").startswith("watching")
    second.reload(wait_until="load")
    second.wait_for_function(SHOWS_PICTURE, timeout=PICTURE_WAIT_MS)
    depth = second.evaluate(CAMERA_PIXELS.replace("cam-rgb", "cam-depth"))
    assert depth["spread"] > 60, "the depth panel shows the depth map"
    for page in (first, second):
        page.context.close()


def test_the_first_screen_says_what_to_do_and_watch_the_expert_drives(
    server: str, browser: Browser
) -> None:
    _pause(server)
    page = _open(browser, server)
    assert page.is_visible("#intro")
    text = page.inner_text("#intro")
    for words in ("wall on the", "right", "guideline", "small holes", "big pits", "W", "Space"):
        assert words in text, f"the first screen says {words!r}"
    watch_model = page.locator("#watch-model")
    page.wait_for_function("document.querySelector('#watch-model').title.includes('train')")
    assert watch_model.is_disabled(), "no model yet: nothing to watch"
    page.click("#watch-expert")
    assert not page.is_visible("#intro")
    _hud(page, "driver", "expert")
    _hud(page, "driving", "driving")
    _moves(server)
    page.reload(wait_until="load")
    page.wait_for_selector("#hud-driver:text('expert')")
    assert not page.is_visible("#intro"), "closed once, it stays closed"
    page.click("#intro-open")
    assert page.is_visible("#intro"), "the ? button brings it back"
    page.context.close()
    _pause(server)


def test_a_replay_says_so_and_stop_ends_it(server: str, browser: Browser) -> None:
    _pause(server)
    page = _open(browser, server)
    page.click("#intro-close")
    page.click("#episodes tr[data-id='4'] button.replay")
    page.wait_for_selector("#replay-banner", state="visible")
    _hud(page, "driver", "replay of episode 4")
    page.wait_for_function(
        f"/^replaying frame [0-9]+ of {REPLAY_FRAMES}$/"
        ".test(document.querySelector('#hud-driving').textContent)"
    )
    page.wait_for_function(  # the banner counts the frames on
        f"/Replaying episode 4 · frame ([3-9]|[1-9][0-9]+) of {REPLAY_FRAMES}/"
        ".test(document.querySelector('#replay-text').textContent)",
        timeout=20_000,
    )
    state = get_json(f"{server}/api/state")
    assert state["replaying"] == 4 and state["replay"]["episode_id"] == 4
    assert state["replay"]["frames"] == REPLAY_FRAMES
    assert 1 <= state["replay"]["frame"] <= REPLAY_FRAMES
    speed = float(page.inner_text("#hud-speed").split()[0])
    assert speed > 0.05, "the HUD shows the replayed robot's speed"
    page.click("#replay-stop")
    page.wait_for_selector("#replay-banner", state="hidden")
    _hud(page, "driving", "paused")
    assert get_json(f"{server}/api/state")["replaying"] is None
    page.context.close()


@pytest.mark.parametrize("size", [(1024, 700), (1440, 900), (1920, 1080)])
def test_the_page_fits_the_window_and_the_3d_view_has_half_of_it(
    server: str, browser: Browser, size: tuple[int, int]
) -> None:
    page = _open(browser, server, *size)
    page.wait_for_function("document.querySelector('#hud-driver').textContent !== '–'")
    fit = page.evaluate(
        """() => {
          const aside = document.querySelector("aside");
          const cam = document.getElementById("cam-rgb").getBoundingClientRect();
          return {
            page: document.documentElement.scrollWidth - window.innerWidth,
            aside: aside.scrollWidth - aside.clientWidth,
            view: document.getElementById("viser").getBoundingClientRect().width / innerWidth,
            camera: [cam.width, cam.bottom],
          };
        }"""
    )
    assert fit["page"] <= 0, f"the page scrolls sideways by {fit['page']} px"
    assert fit["aside"] <= 0, f"the side panel is cut off by {fit['aside']} px"
    assert fit["view"] >= 0.5, f"the 3D view has {fit['view']:.0%} of the width"
    width, bottom = fit["camera"]
    assert width >= 140 and bottom <= size[1], "the camera is shown whole, without scrolling"
    page.context.close()


def test_the_world_selector_loads_a_generated_world(server: str, browser: Browser) -> None:
    """Last of the tests on the module's server: it leaves the tiny world behind."""
    _pause(server)
    page = _open(browser, server)
    page.click("#intro-close")
    page.wait_for_selector("#world option[value='gen:102']", state="attached")
    offered = page.eval_on_selector_all(
        "#world optgroup[label=generated] option", "os => os.map(o => o.value)"
    )
    assert offered == ["gen:101", "gen:102", "gen:103"]
    page.select_option("#world", "gen:102")
    page.wait_for_function(
        "document.querySelector('#message').textContent === 'world gen:102 loaded'",
        timeout=30_000,
    )
    assert get_json(f"{server}/api/state")["world"] == "gen-102"
    page.wait_for_timeout(600)  # a few state updates: the selector keeps showing the world
    assert page.eval_on_selector("#world", "s => s.value") == "gen:102"
    page.context.close()


def _train_shipped(home: Path, world: Path) -> tuple[str, str]:
    """A tiny RDL model (and its autoencoder) in home/shipped, marked shipped the way the
    project's own are, and a newer RDL model in home/models that is not."""
    db = home / "train.db"
    record_demos(db, world)
    ids = []
    for folder in ("shipped", "models"):
        out = subprocess.run(
            [sys.executable, "-m", "rdlnav.cli", "train", "--controller", "rdl", "--db", str(db)]
            + ["--epochs", "2", "--ae-epochs", "2", "--json"],
            env=os.environ | {"RDLNAV_MODELS_DIR": str(home / folder)},
            capture_output=True,
            text=True,
            timeout=300,
            check=True,
        )
        ids.append(json.loads(out.stdout.strip().splitlines()[-1])["model_id"])
    for record in (home / "shipped").glob("*/model.json"):
        record.write_text(json.dumps(json.loads(record.read_text()) | {"shipped": True}))
    return ids[0], ids[1]


def test_watch_rdl_drives_the_shipped_model(tmp_path: Path, browser: Browser) -> None:
    world = write_world(tmp_path)
    shipped, newer = _train_shipped(tmp_path, world)
    with serving(
        db=tmp_path / "drive.db", world=world, home=tmp_path, shipped=tmp_path / "shipped"
    ) as base:
        ids = [m["id"] for m in get_json(f"{base}/api/models")]
        assert shipped in ids and newer in ids
        page = _open(browser, base)
        button = page.locator("#watch-model")
        page.wait_for_function("!document.querySelector('#watch-model').disabled")
        assert button.inner_text() == "Watch RDL"
        note = page.inner_text("#watch-note")
        assert "RDL drives on the Test world, a world it never trained on" in note
        button.click()
        _hud(page, "driver", f"model:{shipped}", timeout=30_000)
        _hud(page, "driving", "driving", timeout=10_000)
        assert get_json(f"{base}/api/state")["world"] == "test", "one click: world and driver"
        page.wait_for_function("document.querySelector('#world').value === 'test'")
        _moves(base)
        page.context.close()
