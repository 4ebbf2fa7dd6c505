"""How a training run reports its progress and learns that it should stop."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["Cancelled", "Progress", "StopCheck", "never", "quiet"]

Progress = Callable[[dict[str, Any]], None]  # one event a call: the CLI prints it, a job stores it
StopCheck = Callable[[], bool]  # asked between epochs; True stops the run with Cancelled


class Cancelled(Exception):
    """Training was asked to stop."""


def quiet(_: dict[str, Any]) -> None:
    """A Progress that reports nothing."""


def never() -> bool:
    """A StopCheck that never stops."""
    return False
