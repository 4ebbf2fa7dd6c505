"""Streams the live robot into viser: body poses at 40 Hz, the trail, and the follow camera."""

from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import viser

from rdlnav.live import LiveSession
from rdlnav.viewer.camera import FollowCfg, follow_view
from rdlnav.viewer.scene import RobotHandles, build_scene
from rdlnav.world import Route

__all__ = ["ViewerCfg", "ViewerStreamer"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class ViewerCfg:
    """Update rates and the follow camera's placement behind the robot."""

    pose_hz: float = 40.0
    trail_hz: float = 2.0
    follow: FollowCfg = field(default_factory=FollowCfg)


class ViewerStreamer:
    """A thread that mirrors the session's published poses into the viser scene."""

    def __init__(
        self, server: viser.ViserServer, session: LiveSession, cfg: ViewerCfg | None = None
    ) -> None:
        self.server, self.session = server, session
        self.cfg = cfg or ViewerCfg()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rdlnav-viewer", daemon=True)
        self._follow: dict[int, bool] = {}
        self._handles: RobotHandles | None = None
        self._route: Route | None = None  # the route of the world the scene shows
        self._world_version = -1
        self.updates = 0
        self.updates_per_s = 0.0
        # The panel holds only the camera choice: minimized, it leaves the small 3D view clear
        # (a click on its bar opens it).
        server.gui.main_panel.minimize()
        server.on_client_connect(self._on_connect)
        server.on_client_disconnect(lambda client: self._follow.pop(client.client_id, None))

    def _on_connect(self, client: viser.ClientHandle) -> None:
        self._follow[client.client_id] = True
        mode = client.gui.add_dropdown("Camera", ("follow", "free"), initial_value="follow")

        @mode.on_update
        def _(_event: object) -> None:
            self._follow[client.client_id] = mode.value == "follow"

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)

    def _run(self) -> None:
        period = 1.0 / self.cfg.pose_hz
        last_trail, window_start, window_count = 0.0, time.monotonic(), 0
        last_version = -1
        next_t = time.monotonic()
        while True:
            next_t = max(next_t + period, time.monotonic() - period)
            if self._stop.wait(max(0.0, next_t - time.monotonic())):
                return
            try:
                poses = self.session.poses
                if poses is None:
                    continue
                if poses.world_version != self._world_version:
                    self._rebuild(poses.world_version)
                if poses.version != last_version:
                    last_version = poses.version
                    self._send_poses(poses)
                    window_count += 1
                now = time.monotonic()
                if now - last_trail >= 1.0 / self.cfg.trail_hz:
                    last_trail = now
                    self._send_trail(poses.trail)
                if now - window_start >= 2.0:
                    self.updates_per_s = window_count / (now - window_start)
                    window_start, window_count = now, 0
            except Exception:  # a viewer hiccup must not stop the stream
                log.exception("viewer update failed")

    def _rebuild(self, version: int) -> None:
        world = self.session.world
        assert world is not None
        self._handles = build_scene(self.server, world, self.session.sim.model)
        self._route = world.route
        self._world_version = version

    def _send_poses(self, poses) -> None:  # noqa: ANN001 (RobotPoses)
        assert self._handles is not None
        with self.server.atomic():
            for name, (pos, quat) in poses.bodies.items():
                frame = self._handles.frames.get(name)
                if frame is not None:
                    frame.position, frame.wxyz = pos, quat
        self.updates += 1
        self._follow_cameras(poses.bodies["robot"])

    def _follow_cameras(self, body: tuple) -> None:
        clients = [
            c for c in self.server.get_clients().values() if self._follow.get(c.client_id, False)
        ]
        if not clients or self._route is None:
            return
        position, (w, qx, qy, qz) = body
        yaw = math.atan2(2 * (w * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        eye, target = follow_view(self._route, tuple(position), yaw, self.cfg.follow)
        for client in clients:
            with client.atomic():
                client.camera.position = eye
                client.camera.look_at = target
                client.camera.up_direction = (0.0, 0.0, 1.0)

    def _send_trail(self, trail: tuple) -> None:
        if len(trail) < 2:
            return
        pts = np.asarray(trail, dtype=np.float32) + np.array([0, 0, 0.05], dtype=np.float32)
        segments = np.stack([pts[:-1], pts[1:]], axis=1)
        self.server.scene.add_line_segments(
            "/trail", segments, colors=(40, 120, 255), thickness=0.04
        )
