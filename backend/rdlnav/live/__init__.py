"""The live session: the simulation thread of the web app, its commands and the keyboard driver."""

from rdlnav.live import commands
from rdlnav.live.keyboard import KeyboardController
from rdlnav.live.session import DRIVERS, LiveCfg, LiveSession, SessionError
from rdlnav.live.snapshots import CameraFrame, RobotPoses, depth_colormap

__all__ = [
    "DRIVERS",
    "CameraFrame",
    "KeyboardController",
    "LiveCfg",
    "LiveSession",
    "RobotPoses",
    "SessionError",
    "commands",
    "depth_colormap",
]
