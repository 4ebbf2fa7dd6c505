"""What the in-process test client needs from the app it talks to."""

from __future__ import annotations

from typing import Any

from rdlnav.api import AppCfg

# Starlette's TestClient sends `Host: testserver` (its WebSockets always do), a name the app
# must be told to answer to, as `rdlnav serve` is told the name of its machine.
TEST_HOST = ("testserver",)


def app_cfg(**kwargs: Any) -> AppCfg:
    """An AppCfg for an app that the test client talks to."""
    return AppCfg(allowed_hosts=TEST_HOST, **kwargs)
