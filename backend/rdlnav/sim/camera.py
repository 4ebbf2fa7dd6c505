"""The Kinect-like RGB-D camera: one render pass gives colour and metric depth.

Created and used on the simulation thread only (it owns a GL context). Before each frame the
static geoms outside the camera's view are moved to a hidden geom group, so the CPU rasteriser
draws only what the camera can see; physics ignores geom groups. Terrain tiles are also skipped
once every point of them lies beyond the depth sensor's range: there they would only give
depth readings that count as "far" either way (in colour, the ground then ends there, and it no
longer hides a guideline further off).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from rdlnav._gl import GLUnavailableError, require_gl
from rdlnav.world import BuiltWorld

__all__ = ["CameraIntrinsics", "RGBDCamera"]

_HIDDEN_GROUP = 5
_COLLISION_GROUP = 3


class CameraIntrinsics:
    """Pinhole intrinsics of a model camera, in pixels."""

    def __init__(self, model: mujoco.MjModel, cam_id: int) -> None:
        self.width, self.height = (int(v) for v in model.cam_resolution[cam_id])
        sensor = model.cam_sensorsize[cam_id]
        focal = model.cam_intrinsic[cam_id]
        if sensor[0] > 0:
            self.fx = float(focal[0] / sensor[0] * self.width)
            self.fy = float(focal[1] / sensor[1] * self.height)
        else:
            self.fy = self.height / 2 / math.tan(math.radians(model.cam_fovy[cam_id]) / 2)
            self.fx = self.fy
        self.cx, self.cy = self.width / 2, self.height / 2

    @property
    def fov_deg(self) -> tuple[float, float]:
        """Horizontal and vertical field of view."""
        return (
            2 * math.degrees(math.atan(self.cx / self.fx)),
            2 * math.degrees(math.atan(self.cy / self.fy)),
        )

    def ray(self, u: float, v: float) -> np.ndarray:
        """Direction in the camera frame (x right, y up, -z forward) through pixel (u, v)."""
        return np.array([(u + 0.5 - self.cx) / self.fx, -(v + 0.5 - self.cy) / self.fy, -1.0])


class RGBDCamera:
    """Renders colour (uint8 HxWx3) and depth in metres along the optical axis (float32 HxW)."""

    def __init__(
        self,
        world: BuiltWorld,
        model: mujoco.MjModel,
        *,
        camera: str = "kinect",
        cull_range_m: float = 9.0,
        depth_range_m: float | None = None,
    ) -> None:
        require_gl()
        self._model = model
        self._cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if self._cam_id < 0:
            raise ValueError(f"the model has no camera named {camera!r}")
        self.intrinsics = CameraIntrinsics(model, self._cam_id)
        w, h = self.intrinsics.width, self.intrinsics.height
        try:
            from mujoco.rendering.classic.gl_context import GLContext

            self._gl = GLContext(w, h)
            self._gl.make_current()
        except Exception as e:  # the GL stack raises many types; all mean the same here
            raise GLUnavailableError(f"cannot start headless OpenGL: {e}") from e
        self._ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._ctx)
        self._ctx.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scene = mujoco.MjvScene(model, maxgeom=2000)
        self._scene.flags[mujoco.mjtRndFlag.mjRND_FOG] = True
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self._opt = mujoco.MjvOption()
        self._opt.geomgroup[_COLLISION_GROUP] = 0
        self._opt.geomgroup[_HIDDEN_GROUP] = 0
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam.fixedcamid = self._cam_id
        self._rect = mujoco.MjrRect(0, 0, w, h)
        self._rgb = np.empty((h, w, 3), dtype=np.uint8)
        self._zbuf = np.empty((h, w), dtype=np.float32)
        near, far = model.vis.map.znear * model.stat.extent, model.vis.map.zfar * model.stat.extent
        # Undo MuJoCo's reversed-Z perspective projection (as mujoco's own Renderer does).
        self._c = -0.5 * (-(far + near) / (far - near)) - 0.5
        self._d = -0.5 * (-(2 * far * near) / (far - near))
        items = world.cullables
        self._cull_ids = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, c.name) for c in items], dtype=int
        )
        self._cull_xy = np.array([(c.cx, c.cy) for c in items]).reshape(-1, 2)
        self._cull_r = np.array([c.radius for c in items])
        self._cull_group = model.geom_group[self._cull_ids].copy()
        # How far each geom may be (its bounding circle's nearest point, in the ground plane)
        # and still be drawn. Terrain: a point in view at ground distance d lies at a depth
        # along the optical axis of at least d times the cosine of the widest angle in view
        # (the image's corners), so past range / that cosine its depth is beyond the sensor's.
        self._cull_range = np.full(len(items), cull_range_m)
        if depth_range_m is not None:
            hx, hy = (math.tan(math.radians(a / 2)) for a in self.intrinsics.fov_deg)
            terrain_m = min(cull_range_m, depth_range_m * math.sqrt(1 + hx * hx + hy * hy))
            tiles = {t.name for t in world.tiles}
            self._cull_range[[c.name in tiles for c in items]] = terrain_m

    def _cull(self, data: mujoco.MjData) -> None:
        """Hide static geoms whose bounding circle lies outside the view (or beyond range)."""
        pos = data.cam_xpos[self._cam_id]
        fwd = -data.cam_xmat[self._cam_id].reshape(3, 3)[:, 2]
        rel = self._cull_xy - pos[:2]
        dist = np.hypot(rel[:, 0], rel[:, 1])
        heading = math.atan2(fwd[1], fwd[0])
        bearing = np.abs((np.arctan2(rel[:, 1], rel[:, 0]) - heading + np.pi) % (2 * np.pi) - np.pi)
        half_fov = math.radians(self.intrinsics.fov_deg[0] / 2)
        margin = np.arcsin(np.clip(self._cull_r / np.maximum(dist, 1e-6), 0, 1))
        near = dist < self._cull_r + 0.5
        visible = near | ((dist < self._cull_range + self._cull_r) & (bearing < half_fov + margin))
        self._model.geom_group[self._cull_ids] = np.where(visible, self._cull_group, _HIDDEN_GROUP)

    def capture(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Render the current state; returns views into internal buffers (copy to keep)."""
        self._gl.make_current()
        self._cull(data)
        mujoco.mjv_updateScene(
            self._model, data, self._opt, None, self._cam, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        self._model.geom_group[self._cull_ids] = self._cull_group
        mujoco.mjr_render(self._rect, self._scene, self._ctx)
        mujoco.mjr_readPixels(self._rgb, self._zbuf, self._rect, self._ctx)
        rgb = np.flipud(self._rgb)
        depth = (self._d / (np.flipud(self._zbuf).astype(np.float64) + self._c)).astype(np.float32)
        return rgb, depth

    def close(self) -> None:
        """Free the GL resources (idempotent)."""
        if getattr(self, "_ctx", None) is not None:
            self._gl.make_current()
            self._ctx.free()
            self._ctx = None
            self._gl.free()
