"""Typed commands for the simulation thread: web handlers and viser callbacks only enqueue these."""

from __future__ import annotations

from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Literal

__all__ = [
    "Action",
    "ActionKind",
    "Command",
    "DeadMan",
    "DiscardRecording",
    "Key",
    "Replay",
    "KeyName",
    "SetDriver",
    "StartRecording",
    "StopRecording",
    "SwitchWorld",
]

KeyName = Literal["left", "right"]
ActionKind = Literal["start", "pause", "reset", "next_start"]


@dataclass(kw_only=True)
class _Base:
    reply: Future = field(default_factory=Future, repr=False, compare=False)


@dataclass(kw_only=True)
class Key(_Base):
    """A steering key went down or up."""

    key: KeyName
    down: bool


@dataclass(kw_only=True)
class Action(_Base):
    """Start driving, pause, reset to the current start pose, or go to the next start pose."""

    kind: ActionKind


@dataclass(kw_only=True)
class SetDriver(_Base):
    """Choose who drives the live robot (keyboard, expert, random, model:ID) and start driving;
    with `world`, load that world first (recording stops), all in one step."""

    driver: str
    world: str | None = None


@dataclass(kw_only=True)
class StartRecording(_Base):
    """Record whatever drives into a new episode."""

    operator: str | None = None
    notes: str = ""
    tags: list[str] = field(default_factory=list)


@dataclass(kw_only=True)
class StopRecording(_Base):
    """Close the episode being recorded (complete)."""


@dataclass(kw_only=True)
class DiscardRecording(_Base):
    """Stop recording and delete the episode being recorded."""


@dataclass(kw_only=True)
class SwitchWorld(_Base):
    """Load another world file (recording stops first)."""

    world: str


@dataclass(kw_only=True)
class Replay(_Base):
    """Show a recorded episode in the 3D view from its recorded poses (driving pauses)."""

    episode_id: int
    world: str
    qpos: list = field(default_factory=list, repr=False)


@dataclass(kw_only=True)
class DeadMan(_Base):
    """The driving tab went away or silent: release its keys and stop keyboard driving."""


Command = (
    Replay
    | Key
    | Action
    | SetDriver
    | StartRecording
    | StopRecording
    | DiscardRecording
    | SwitchWorld
    | DeadMan
)
