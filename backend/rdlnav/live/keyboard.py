"""The keyboard driver: held steering keys become the paper's commands."""

from __future__ import annotations

from rdlnav.control import COMMANDS, CommandSet
from rdlnav.live.commands import KeyName
from rdlnav.sim import Observation

__all__ = ["KeyboardController"]


class KeyboardController:
    """Left held: turn left (+30); Right held: turn right (-20); none: straight (0).

    With both held, the one pressed last wins.
    """

    name = "keyboard"

    def __init__(self, commands: CommandSet = COMMANDS) -> None:
        self._commands = commands
        self._held: list[KeyName] = []

    @property
    def held(self) -> list[KeyName]:
        return list(self._held)

    def press(self, key: KeyName) -> None:
        if key in self._held:
            self._held.remove(key)
        self._held.append(key)

    def release(self, key: KeyName) -> None:
        if key in self._held:
            self._held.remove(key)

    def release_all(self) -> None:
        self._held.clear()

    def command(self) -> float:
        if not self._held:
            return self._commands.snap(0.0)
        values = self._commands.values
        return max(values) if self._held[-1] == "left" else min(values)

    def reset(self) -> None:
        """Keys are physical state: a new episode does not release them."""

    def act(self, obs: Observation) -> float:
        return self.command()
