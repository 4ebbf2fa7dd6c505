"""Progress of long CLI work on stderr: a bar with rate and time left on a terminal (tqdm),
plain lines at most every few seconds otherwise (logs, CI, pipes)."""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

__all__ = ["Progress"]


class Progress:
    """Progress of `total` units of work labelled `label`.

    Args:
        unit: what is counted ("steps", "epochs", "runs").
        every_s: without a terminal, the shortest time between two plain lines.
        stream: where it goes (default stderr); a bar only if it is a terminal.
    """

    def __init__(
        self,
        label: str,
        total: int,
        *,
        unit: str = "steps",
        every_s: float = 2.0,
        stream: TextIO | None = None,
    ) -> None:
        self.label, self.total, self.unit, self.every_s = label, total, unit, every_s
        self.stream = stream or sys.stderr
        self.t0 = self.last = time.monotonic()
        self._bar: Any = None
        if self.stream.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=label, unit=unit, file=self.stream, leave=True)

    def update(self, done: int, note: str = "") -> None:
        """Move to `done` units; without a terminal, print a line if `every_s` has passed
        since the last one, or the work is done."""
        if self._bar is not None:
            self._bar.update(done - self._bar.n)
            if note:
                self._bar.set_postfix_str(note, refresh=False)
            if done >= self.total:
                self.close()
            return
        now = time.monotonic()
        if now - self.last < self.every_s and done < self.total:
            return
        self.last = now
        rate = done / max(now - self.t0, 1e-9)
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        print(
            f"{self.label}: {done}/{self.total} {self.unit} ({100 * done / self.total:.0f}%), "
            f"{rate:.1f} {self.unit}/s, {eta:.0f} s left" + (f", {note}" if note else ""),
            file=self.stream,
            flush=True,
        )

    def write(self, line: str) -> None:
        """A line of its own (above the bar on a terminal)."""
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    @property
    def bar(self) -> bool:
        """Whether a bar is drawn (stderr is a terminal)."""
        return self._bar is not None

    def close(self) -> None:
        """End the bar, if one is drawn."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


class StageBars:
    """Progress of a pipeline of stages (reproduce): a bar per stage on a terminal, with the
    pipeline's lines above it; plain lines otherwise ("<stage>: k/n <unit> done").

    `log` and `count` are the pipeline's two callbacks (rdlnav.evaluation.progress.Tell).
    """

    def __init__(self, prefix: str, *, stream: TextIO | None = None) -> None:
        self.prefix = prefix
        self.stream = stream or sys.stderr
        self._stage: str | None = None
        self._bar: Progress | None = None

    def log(self, line: str) -> None:
        """A line of the pipeline's, above the bar if one is drawn."""
        text = f"{self.prefix}: {line}"
        if self._bar is not None:
            self._bar.write(text)
        else:
            print(text, file=self.stream, flush=True)

    def count(self, stage: str, done: int, total: int, unit: str) -> None:
        """`done` of the stage's `total` units are finished."""
        if not self.stream.isatty():
            self.log(f"{stage}: {done}/{total} {unit} done")
            return
        if stage != self._stage or self._bar is None:
            self.close()
            self._stage = stage
            self._bar = Progress(f"{self.prefix} {stage}", total, unit=unit, stream=self.stream)
        self._bar.update(done)
        if done >= total:
            self._bar = None

    def close(self) -> None:
        """End the bar being drawn, if any."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
