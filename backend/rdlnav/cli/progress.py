"""Progress lines on stderr for long headless drives."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """Progress on stderr, at most every `every_s` seconds, so long runs show they live."""

    def __init__(self, label: str, total: int, every_s: float = 2.0) -> None:
        self.label, self.total, self.every_s = label, total, every_s
        self.t0 = self.last = time.monotonic()

    def update(self, done: int) -> None:
        """Print a line if `every_s` has passed since the last one, or the drive is done."""
        now = time.monotonic()
        if now - self.last < self.every_s and done < self.total:
            return
        self.last = now
        rate = done / max(now - self.t0, 1e-9)
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        print(
            f"{self.label}: {done}/{self.total} steps ({100 * done / self.total:.0f}%), "
            f"{rate:.1f} steps/s, {eta:.0f} s left",
            file=sys.stderr,
            flush=True,
        )
