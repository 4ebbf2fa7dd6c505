"""The live session: the simulation thread of the web app, its commands and the keyboard driver."""

from rdlnav.learning.drivers import DRIVER_NAMES as DRIVERS
from rdlnav.live import commands
from rdlnav.live.errors import SessionError
from rdlnav.live.keyboard import KeyboardController
from rdlnav.live.session import LiveCfg, LiveSession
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
