"""The simulation: one robot in one world, stepped one control period at a time.

A control step is: the controller reads the latest Observation and returns a command; `step`
sets the target heading, runs the physics for one control period with the heading controller at
100 Hz, renders the camera, computes features and failure flags, and returns the next
Observation. When an observation shows a fall or a lost trajectory, the next `step` is the
supervisor's: it puts the robot back on the route instead of driving, past the pit it fell
into or past where it last saw the guideline.

Only the thread that created a Simulation may call it (it owns MjData and a GL context).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from rdlnav.perception import Features, Perception, PerceptionCfg
from rdlnav.sim.camera import RGBDCamera
from rdlnav.sim.drive import DriveCfg, HeadingController
from rdlnav.sim.failures import FailureFlags, FailureMonitor
from rdlnav.world import BuiltWorld

__all__ = ["Imu", "Observation", "Pose", "SimCfg", "Simulation"]

_WHEELS_LEFT = ("wheel_fl", "wheel_rl")
_WHEELS_RIGHT = ("wheel_fr", "wheel_rr")
_CONTROL_EVERY = 2  # physics steps (5 ms) per heading-loop update


@dataclass(frozen=True, kw_only=True)
class SimCfg:
    """How the simulation runs. The paper samples at 2.5 Hz: one control step every 0.4 s."""

    control_period_s: float = 0.4
    drive: DriveCfg = field(default_factory=DriveCfg)
    perception: PerceptionCfg = field(default_factory=PerceptionCfg)
    reset_ahead_m: float = 2.0
    reset_pit_clearance_m: float = 0.7
    settle_s: float = 0.2
    spawn_lift_m: float = 0.02


@dataclass(frozen=True, kw_only=True)
class Pose:
    """Robot pose: position in metres, angles in degrees."""

    x: float
    y: float
    z: float
    yaw_deg: float
    roll_deg: float
    pitch_deg: float


@dataclass(frozen=True, kw_only=True)
class Imu:
    """The IMU: gyro (rad/s), accelerometer (m/s^2), orientation quaternion (w, x, y, z)."""

    gyro: np.ndarray
    acc: np.ndarray
    quat: np.ndarray


@dataclass(frozen=True, kw_only=True)
class Observation:
    """Everything known after a control step; controllers see it, the recorder stores it."""

    step: int
    t: float
    rgb: np.ndarray
    depth: np.ndarray
    features: Features
    pose: Pose
    imu: Imu
    speed_mps: float
    wall_distance_m: float
    route_s: float
    failures: FailureFlags
    reset: bool
    qpos: np.ndarray
    qvel: np.ndarray


def _euler_deg(q: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in degrees of a (w, x, y, z) quaternion, ZYX convention."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return math.degrees(roll), math.degrees(pitch), math.degrees(yaw)


class Simulation:
    """A MuJoCo simulation of the robot in a BuiltWorld, with camera, IMU and failures."""

    def __init__(self, world: BuiltWorld, cfg: SimCfg | None = None) -> None:
        self.world = world
        self.cfg = cfg or SimCfg()
        self.model = world.compile()
        self.data = mujoco.MjData(self.model)
        self.camera = RGBDCamera(
            world, self.model, depth_range_m=self.cfg.perception.depth_max_m
        )
        self.perception = Perception(self.cfg.perception)
        self.heading = HeadingController(self.cfg.drive)
        self.monitor = FailureMonitor(world.spec.failures)
        m = self.model
        root = m.joint("robot_root")
        self._qadr, self._vadr = int(root.qposadr[0]), int(root.dofadr[0])
        self._left = np.array([m.actuator(n).id for n in _WHEELS_LEFT])
        self._right = np.array([m.actuator(n).id for n in _WHEELS_RIGHT])
        self._sensor = {
            n: (int(m.sensor(n).adr[0]), int(m.sensor(n).dim[0]))
            for n in ("imu_gyro", "imu_acc", "imu_quat")
        }
        self._substeps = max(1, round(self.cfg.control_period_s / m.opt.timestep))
        self.step_index = 0
        self.step_command = 0.0
        self._period_yaw = 0.0
        self.last: Observation | None = None
        # Arc length of the route where the guideline was last in view: a lost robot goes
        # back there, not to wherever it wandered (which could skip a stretch of the route).
        self._last_seen_s: float | None = None

    @property
    def control_period_s(self) -> float:
        return self._substeps * self.model.opt.timestep

    # -- placing the robot -------------------------------------------------------------------

    def reset(self, start: int = 0) -> Observation:
        """Put the robot on start pose `start` of the world and begin a new episode."""
        mujoco.mj_resetData(self.model, self.data)
        self.step_index = 0
        self._last_seen_s = None
        self._place(*self.world.start_pose(start))
        return self._observe(reset=True)

    def _place(self, x: float, y: float, yaw: float) -> None:
        r = self.cfg.drive.wheel_radius_m
        z = max(
            self.world.terrain.height_at(x + dx, y + dy)
            for dx in (-0.25, 0, 0.25)
            for dy in (-0.25, 0, 0.25)
        )
        qpos, qvel = self.data.qpos, self.data.qvel
        qpos[self._qadr : self._qadr + 3] = (x, y, z + r + self.cfg.spawn_lift_m)
        qpos[self._qadr + 3 : self._qadr + 7] = (math.cos(yaw / 2), 0, 0, math.sin(yaw / 2))
        qvel[:] = 0
        self.heading.set_target(yaw)
        self.perception.reset()
        self.monitor.reset()
        self.heading.moving = False
        self._advance(self.cfg.settle_s)
        self.heading.moving = True

    def _supervisor_reset(self) -> None:
        """Put the robot back on the route a little past where it failed, clear of pits.

        After a fall that is past the pit it fell into. After a lost trajectory it is past the
        point where the guideline was last in view: the robot has wandered off since, and
        putting it on the route nearest to where it wandered would let it skip the stretch of
        route (and the pits on it) it never drove. The place it is put down counts as seen, so
        a robot lost again before it sees the guideline still gets on, 2 m at a time.
        """
        route, spec = self.world.route, self.world.spec
        s, _ = route.project(self.data.qpos[self._qadr : self._qadr + 2])
        flags = self.last.failures if self.last is not None else None
        lost = flags is not None and flags.lost_trajectory and not flags.falling
        base = self._last_seen_s if lost and self._last_seen_s is not None else float(s[0])
        s_new = base + self.cfg.reset_ahead_m
        offset = spec.route.desired_offset_m
        for _ in range(int(route.length / 0.5)):
            x, y, yaw = route.pose_at(s_new, offset)
            if all(
                math.hypot(x - p.x, y - p.y) > p.radius + self.cfg.reset_pit_clearance_m
                for p in spec.terrain.pits
            ):
                break
            s_new += 0.5
        self._place(x, y, yaw)
        self._last_seen_s = s_new % route.length

    # -- stepping ----------------------------------------------------------------------------

    def kinematics(self) -> tuple[float, float, float, float, float]:
        """(x, y, yaw in degrees, ground speed in m/s, yaw rate in degrees/s) right now."""
        q, v = self.data.qpos, self.data.qvel
        return (
            float(q[self._qadr]),
            float(q[self._qadr + 1]),
            math.degrees(self._yaw()),
            float(np.hypot(v[self._vadr], v[self._vadr + 1])),
            math.degrees(float(v[self._vadr + 5])),
        )

    def _yaw(self) -> float:
        w, x, y, z = self.data.qpos[self._qadr + 3 : self._qadr + 7].tolist()
        return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    def _advance(self, seconds: float) -> None:
        m, d = self.model, self.data
        n = max(1, round(seconds / m.opt.timestep))
        for k in range(0, n, _CONTROL_EVERY):  # the heading loop runs at 100 Hz
            left, right = self.heading.wheel_speeds(self._yaw())
            d.ctrl[self._left] = left
            d.ctrl[self._right] = right
            mujoco.mj_step(m, d, min(_CONTROL_EVERY, n - k))

    @property
    def needs_recovery(self) -> bool:
        """The last observation shows a fall or a lost trajectory."""
        return self.last is not None and self.last.failures.needs_reset

    def recover(self) -> Observation:
        """The supervisor's step: put the robot back on the route and observe."""
        self._supervisor_reset()
        self.step_index += 1
        return self._observe(reset=True)

    def begin_step(self, command_deg: float) -> None:
        """Start a control step: the target heading becomes the heading now plus the command."""
        self._period_yaw = self._yaw()
        self.relabel(command_deg)

    def relabel(self, command_deg: float) -> None:
        """Change the command of the step in progress, as if it had been chosen at its start.

        The target heading is measured from the heading at the start of the step, so a late
        change still ends the step where a controller choosing it on time would have.
        """
        self.step_command = float(command_deg)
        self.heading.set_target(self._period_yaw + math.radians(command_deg))

    def advance(self, seconds: float) -> None:
        """Run the physics (and the heading loop) for `seconds` of simulated time."""
        self._advance(seconds)

    def end_step(self) -> Observation:
        """Finish the control step: the command joins the history, and the robot is observed."""
        self.perception.record_command(self.step_command)
        self.step_index += 1
        return self._observe(reset=False)

    def step(self, command_deg: float) -> Observation:
        """Run one control step with the given heading change (degrees) and observe."""
        if self.needs_recovery:
            return self.recover()
        self.begin_step(command_deg)
        self._advance(self.control_period_s)
        return self.end_step()

    def show_state(self, qpos: np.ndarray) -> None:
        """Put the model in a recorded configuration (for replay); no physics runs."""
        self._last_seen_s = None  # moved by hand: where it last saw the guideline is moot
        self.data.qpos[:] = qpos
        self.data.qvel[:] = 0
        mujoco.mj_forward(self.model, self.data)

    def render_view(self) -> tuple[np.ndarray, np.ndarray, Features]:
        """Camera images and features of the state now, for display; changes nothing."""
        rgb, depth = self.camera.capture(self.data)
        return rgb.copy(), depth, self.perception.compute(rgb, depth)

    # -- sensing -----------------------------------------------------------------------------

    def _read(self, name: str) -> np.ndarray:
        adr, dim = self._sensor[name]
        return self.data.sensordata[adr : adr + dim].copy()

    def _observe(self, *, reset: bool) -> Observation:
        d = self.data
        rgb, depth = self.camera.capture(d)
        features = self.perception.compute(rgb, depth)
        x, y, z = (float(v) for v in d.qpos[self._qadr : self._qadr + 3])
        roll, pitch, yaw = _euler_deg(d.qpos[self._qadr + 3 : self._qadr + 7])
        s, dist = self.world.route.project(np.array([x, y]))
        ground = self.world.terrain.height_at(x, y, nominal=True)
        drop = ground + self.cfg.drive.wheel_radius_m - z
        flags = self.monitor.check(
            guideline_visible=features.guideline_visible,
            wall_distance_m=float(dist[0]),
            roll_deg=roll,
            pitch_deg=pitch,
            axle_drop_m=drop,
        )
        obs = Observation(
            step=self.step_index,
            t=float(d.time),
            rgb=rgb.copy(),
            depth=depth,
            features=features,
            pose=Pose(x=x, y=y, z=z, yaw_deg=yaw, roll_deg=roll, pitch_deg=pitch),
            imu=Imu(
                gyro=self._read("imu_gyro"), acc=self._read("imu_acc"), quat=self._read("imu_quat")
            ),
            speed_mps=float(np.hypot(*d.qvel[self._vadr : self._vadr + 2])),
            wall_distance_m=float(dist[0]),
            route_s=float(s[0]),
            failures=flags,
            reset=reset,
            qpos=d.qpos.copy(),
            qvel=d.qvel.copy(),
        )
        if features.guideline_visible:
            self._last_seen_s = float(s[0])
        self.last = obs
        return obs

    def close(self) -> None:
        """Release the renderer."""
        self.camera.close()
