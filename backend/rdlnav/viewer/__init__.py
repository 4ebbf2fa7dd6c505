"""The viser 3D view: the static scene of a world and the live robot streamed into it."""

from rdlnav.viewer.scene import RobotHandles, build_scene
from rdlnav.viewer.stream import ViewerCfg, ViewerStreamer

__all__ = ["RobotHandles", "ViewerCfg", "ViewerStreamer", "build_scene"]
