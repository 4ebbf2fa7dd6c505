"""The static 3D scene in viser: sky, ground, wall, guideline and robot."""

from __future__ import annotations

import numpy as np
import trimesh
import viser

from rdlnav.viewer.ground import matte_glb, skirt_mesh, terrain_mesh
from rdlnav.world import BuiltWorld

__all__ = ["RobotHandles", "build_scene", "guideline_mesh", "wall_mesh"]

_WHEELS = ("wheel_fl", "wheel_rl", "wheel_fr", "wheel_rr")
_NO_SHADOW = {"cast_shadow": False, "receive_shadow": False}
_ZENITH = (92, 146, 206)
_HAZE = (208, 220, 230)
_SKY_ROWS = 256
_SKY_HORIZON = 0.3  # of the view's height, from the top, where the sky has faded to haze
_FOG_NEAR_M = 40.0
_FOG_FAR_M = 160.0


class RobotHandles:
    """The scene nodes that move with the robot, keyed by MuJoCo body name."""

    def __init__(self, frames: dict[str, viser.FrameHandle], trail_name: str) -> None:
        self.frames = frames
        self.trail_name = trail_name


def _placement(model, geom: int) -> np.ndarray:  # noqa: ANN001 (mujoco.MjModel)
    """The 4 x 4 pose of a world-body geom: MuJoCo keeps its mesh re-centred about it."""
    transform = trimesh.transformations.quaternion_matrix(model.geom_quat[geom])  # w, x, y, z
    transform[:3, 3] = model.geom_pos[geom]
    return transform


def _geoms(model, prefix: str) -> list[int]:  # noqa: ANN001
    return [i for i in range(model.ngeom) if model.geom(i).name.startswith(prefix)]


def wall_mesh(model) -> trimesh.Trimesh:  # noqa: ANN001
    """The wall's boxes, in world coordinates."""
    parts = []
    for i in _geoms(model, "wall_"):
        box = trimesh.creation.box(extents=2 * model.geom_size[i])
        box.apply_transform(_placement(model, i))
        parts.append(box)
    return trimesh.util.concatenate(parts)


def guideline_mesh(model) -> trimesh.Trimesh:  # noqa: ANN001
    """The guideline's ribbons, in world coordinates, lying on the ground beside the wall."""
    parts = []
    for i in _geoms(model, "guideline_"):
        m = model.geom_dataid[i]
        va, vn = model.mesh_vertadr[m], model.mesh_vertnum[m]
        fa, fn = model.mesh_faceadr[m], model.mesh_facenum[m]
        piece = trimesh.Trimesh(
            vertices=model.mesh_vert[va : va + vn],
            faces=model.mesh_face[fa : fa + fn],
            process=False,
        )
        piece.apply_transform(_placement(model, i))
        parts.append(piece)
    return trimesh.util.concatenate(parts)


def _add_robot(server: viser.ViserServer) -> dict[str, viser.FrameHandle]:
    scene = server.scene
    frames = {"robot": scene.add_frame("/robot", show_axes=False)}
    scene.add_box(
        "/robot/chassis",
        color=(200, 30, 25),
        dimensions=(0.38, 0.27, 0.14),
        position=(0, 0, 0.06),
        **_NO_SHADOW,
    )
    scene.add_box(
        "/robot/deck",
        color=(40, 40, 40),
        dimensions=(0.4, 0.32, 0.024),
        position=(0, 0, 0.142),
        **_NO_SHADOW,
    )
    scene.add_cylinder(
        "/robot/mast",
        radius=0.015,
        height=0.48,
        color=(80, 80, 80),
        position=(0.08, 0, 0.39),
        **_NO_SHADOW,
    )
    scene.add_box(
        "/robot/kinect",
        color=(15, 15, 15),
        dimensions=(0.06, 0.28, 0.05),
        position=(0.1, 0, 0.64),
        **_NO_SHADOW,
    )
    for name in _WHEELS:
        frames[name] = scene.add_frame(f"/{name}", show_axes=False)
        # viser cylinders stand along z; the wheel axle is the body's y axis.
        scene.add_cylinder(
            f"/{name}/tyre",
            radius=0.1075,
            height=0.09,
            color=(25, 25, 25),
            wxyz=(np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0),
            **_NO_SHADOW,
        )
    return frames


def _add_sky(scene: viser.SceneApi) -> None:
    """A sky behind everything, and haze of the horizon's colour that hides the far ground."""
    t = np.clip(np.linspace(0.0, 1.0, _SKY_ROWS) / _SKY_HORIZON, 0.0, 1.0)
    t = t * t * (3 - 2 * t)
    rows = np.array(_ZENITH) * (1 - t[:, None]) + np.array(_HAZE) * t[:, None]
    image = np.repeat(rows[:, None, :], 2, axis=1).astype(np.uint8)
    scene.set_background_image(image, format="png")
    # The background image is shown as it is, but the fog's colour is taken as linear and
    # encoded to sRGB on output: decode it first, or the far ground turns whiter than the sky.
    haze = np.array(_HAZE) / 255
    linear = np.where(haze <= 0.04045, haze / 12.92, ((haze + 0.055) / 1.055) ** 2.4)
    scene.configure_fog(_FOG_NEAR_M, _FOG_FAR_M, color=tuple(float(c) for c in linear))


def _add_lights(scene: viser.SceneApi) -> None:
    """Cheap lighting: browsers without a GPU render in software, where shadows and image-based
    lighting cost seconds a frame."""
    scene.configure_environment_map(None)
    scene.configure_default_lights(enabled=False, cast_shadow=False)
    scene.add_light_ambient("/light/ambient", intensity=0.6)
    scene.add_light_hemisphere(
        "/light/sky", sky_color=_ZENITH, ground_color=(150, 125, 95), intensity=1.0
    )
    scene.add_light_directional("/light/sun", intensity=1.8, position=(-10.0, -6.0, 30.0))


def build_scene(server: viser.ViserServer, world: BuiltWorld, model) -> RobotHandles:  # noqa: ANN001
    """Replace the scene with `world`; returns the handles that follow the robot."""
    scene = server.scene
    scene.reset()
    scene.set_up_direction("+z")
    _add_lights(scene)
    _add_sky(scene)
    scene.add_glb("/terrain", matte_glb(terrain_mesh(world)), **_NO_SHADOW)
    scene.add_glb("/ground", matte_glb(skirt_mesh(world)), **_NO_SHADOW)
    walls = wall_mesh(model)
    scene.add_mesh_simple(
        "/wall",
        walls.vertices,
        walls.faces,
        color=tuple(int(255 * c) for c in world.spec.route.wall_color),
        flat_shading=True,
        **_NO_SHADOW,
    )
    guide = guideline_mesh(model)
    scene.add_mesh_simple(
        "/guideline",
        guide.vertices,
        guide.faces,
        color=tuple(int(255 * c) for c in world.spec.guideline.color),
        **_NO_SHADOW,
    )
    frames = _add_robot(server)
    return RobotHandles(frames, "/trail")
