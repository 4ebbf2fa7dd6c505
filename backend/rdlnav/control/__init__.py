"""Controllers: one protocol for everything that drives the robot."""

from rdlnav.control.base import COMMANDS, CommandSet, Controller, OutputMode
from rdlnav.control.expert import ExpertCfg, ExpertController
from rdlnav.control.expert_track import TrackPoint, expert_track
from rdlnav.control.random_walk import RandomWalkCfg, RandomWalkController
from rdlnav.control.rollout import RolloutResult, rollout
from rdlnav.control.takeover import GatedController, TakeoverCfg, TakeoverGate

__all__ = [
    "COMMANDS",
    "CommandSet",
    "Controller",
    "ExpertCfg",
    "ExpertController",
    "GatedController",
    "OutputMode",
    "RandomWalkCfg",
    "RandomWalkController",
    "RolloutResult",
    "TakeoverCfg",
    "TakeoverGate",
    "TrackPoint",
    "expert_track",
    "rollout",
]
