"""Where a long pipeline reports: a line for each thing worth saying, and a count of each
stage's work (which a terminal shows as a bar, and anything else as plain lines)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Count", "Log", "Tell"]

Log = Callable[[str], None]
Count = Callable[[str, int, int, str], None]  # stage, done, total, unit


@dataclass(frozen=True)
class Tell:
    """Lines go to `log`; counts to `count`, else to `log` as "<stage>: k/n <unit> done"."""

    log: Log
    count: Count | None = None

    def done(self, stage: str, done: int, total: int, unit: str = "runs") -> None:
        """`done` of the stage's `total` units of work are finished."""
        if self.count is not None:
            self.count(stage, done, total, unit)
        else:
            self.log(f"{stage}: {done}/{total} {unit} done")
