"""The Controller protocol and the paper's command set."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

from rdlnav.sim import Observation

__all__ = ["COMMANDS", "CommandSet", "Controller", "OutputMode"]

OutputMode = Literal["snap", "continuous"]


@dataclass(frozen=True, kw_only=True)
class CommandSet:
    """Heading changes in degrees per control step: -20 turns right, 0 straight, +30 left.

    Learned controllers output a real value. In "snap" mode it becomes the nearest command; in
    "continuous" mode it is applied as it is, clipped to [min, max].
    """

    values: tuple[float, ...] = (-20.0, 0.0, 30.0)

    def snap(self, value: float) -> float:
        return min(self.values, key=lambda c: abs(c - value))

    def clip(self, value: float) -> float:
        return max(min(self.values), min(max(self.values), value))

    def apply(self, value: float, mode: OutputMode) -> float:
        return self.snap(value) if mode == "snap" else self.clip(value)


COMMANDS = CommandSet()


@runtime_checkable
class Controller(Protocol):
    """Anything that drives: keyboard, scripted expert, random walk, learned models."""

    name: str

    def reset(self) -> None:
        """Forget any memory: a new episode starts."""

    def act(self, obs: Observation) -> float:
        """The heading change in degrees for the step after `obs`."""
