"""Take the README's screenshot of the drive page while the expert drives: docs/images/drive.jpg.

Starts `rdlnav serve` on a free loopback port with a temporary database and model folder,
lets the scripted expert drive, opens the drive page in a headless Chromium at 1440x900, waits
until the 3D view and the camera panels have drawn, saves the screenshot and stops the server.

    MUJOCO_GL=egl .venv/bin/python scripts/screenshot_drive.py [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from playwright.sync_api import Error as PlaywrightError
from playwright.sync_api import Page

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the Chromium the browser tests drive
from tests.e2e.browser import chromium  # noqa: E402

# A camera canvas has drawn once it holds a pixel that is not transparent.
_DRAWN = """id => {
  const c = document.getElementById(id);
  const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
  for (let i = 3; i < d.length; i += 4) if (d[i] !== 0) return true;
  return false;
}"""


def _free_port() -> int:
    """A TCP port on loopback that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _call(url: str, body: dict | None = None) -> dict:
    """GET (or POST a JSON body to) a route of the app and return its JSON answer."""
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(url, data=data, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.loads(r.read())


def _serve(home: Path) -> tuple[subprocess.Popen, str]:
    """`rdlnav serve` on a free port with its data under `home`, once it reports healthy."""
    port = _free_port()
    rdlnav = Path(sys.executable).with_name("rdlnav")
    cmd = [str(rdlnav), "serve", "--port", str(port), "--db", str(home / "rdlnav.db")]
    env = os.environ | {
        "RDLNAV_MODELS_DIR": str(home / "models"),
        "RDLNAV_DATASETS_DIR": str(home / "datasets"),
    }
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{port}"
    try:
        _wait_healthy(proc, base, timeout_s=120)
    except BaseException:
        proc.kill()
        raise
    return proc, base


def _wait_healthy(proc: subprocess.Popen, base: str, *, timeout_s: float) -> None:
    """Return once the server reports a running simulation; SystemExit if it never does."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"rdlnav serve exited with code {proc.returncode}")
        try:
            if _call(f"{base}/api/health")["simulation"]:
                return
        except OSError:
            time.sleep(0.5)
    raise SystemExit(f"rdlnav serve did not become healthy in {timeout_s:.0f} s")


def _dismiss_notice(page: Page, *, timeout_ms: int) -> None:
    """Close the 3D view's "software WebGL" notice, which a GPU-less browser always shows."""
    close = page.frame_locator("#viser").locator(
        "[class*=Notification-root]:has-text('Software WebGL') button"
    )
    try:
        close.click(timeout=timeout_ms)
    except PlaywrightError:
        pass  # no notice: the browser rendered with a GPU


def _shoot(page: Page, base: str, out: Path) -> None:
    """Open the drive page, wait for the 3D view and both camera panels, save the picture."""
    page.goto(base + "/", wait_until="load")
    page.frame_locator("#viser").get_by_text("Connected").wait_for(timeout=60_000)
    for canvas in ("cam-rgb", "cam-depth"):
        page.wait_for_function(f"({_DRAWN})('{canvas}')", timeout=60_000)
    _dismiss_notice(page, timeout_ms=10_000)
    if page.is_visible("#intro"):  # the first visit's help; the README's text says the keys
        page.click("#intro-close")
    page.wait_for_timeout(8000)  # the robot drives on; the 3D view follows and settles
    _dismiss_notice(page, timeout_ms=1000)  # in case it appeared late
    out.parent.mkdir(parents=True, exist_ok=True)
    jpeg = out.suffix.lower() in (".jpg", ".jpeg")
    page.screenshot(path=str(out), **({"type": "jpeg", "quality": 82} if jpeg else {}))


def main() -> None:
    """Serve, let the expert drive, screenshot the drive page, stop the server."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "images" / "drive.jpg")
    args = parser.parse_args()
    # A SIGTERM (from `timeout`, say) unwinds through the `finally` below, so that the server
    # this script started stops with it.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    with tempfile.TemporaryDirectory(prefix="rdlnav-shot-") as tmp:
        proc, base = _serve(Path(tmp))
        try:
            _call(f"{base}/api/drive", {"driver": "expert"})
            with chromium() as browser:
                page = browser.new_page(viewport={"width": 1440, "height": 900})
                _shoot(page, base, args.out)
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    print(f"wrote {args.out} ({args.out.stat().st_size // 1024} KB)")


if __name__ == "__main__":
    main()
