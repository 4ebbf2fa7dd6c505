"""The simulation: stepping, heading controller, RGB-D camera, IMU, failures and resets."""

from rdlnav.sim.camera import CameraIntrinsics, RGBDCamera
from rdlnav.sim.drive import DriveCfg, HeadingController
from rdlnav.sim.failures import FAILURE_KEYS, FailureCounts, FailureFlags, FailureMonitor
from rdlnav.sim.simulation import Imu, Observation, Pose, SimCfg, Simulation

__all__ = [
    "FAILURE_KEYS",
    "CameraIntrinsics",
    "DriveCfg",
    "FailureCounts",
    "FailureFlags",
    "FailureMonitor",
    "HeadingController",
    "Imu",
    "Observation",
    "Pose",
    "RGBDCamera",
    "SimCfg",
    "Simulation",
]
