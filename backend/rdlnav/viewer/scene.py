"""The static 3D scene in viser: terrain (holes and pits shaded dark), wall, guideline, robot."""

from __future__ import annotations

import json

import numpy as np
import trimesh
import viser

from rdlnav.world import BuiltWorld

__all__ = ["RobotHandles", "build_scene"]

_WHEELS = ("wheel_fl", "wheel_rl", "wheel_fr", "wheel_rr")
_NO_SHADOW = {"cast_shadow": False, "receive_shadow": False}


class RobotHandles:
    """The scene nodes that move with the robot, keyed by MuJoCo body name."""

    def __init__(self, frames: dict[str, viser.FrameHandle], trail_name: str) -> None:
        self.frames = frames
        self.trail_name = trail_name


def _terrain_mesh(world: BuiltWorld, step: int = 2) -> trimesh.Trimesh:
    """The heightfield every `step` cells, for a browser that may render on the CPU.

    Each vertex takes the lowest height of its block, so holes smaller than the display grid
    still show, and is shaded by how far it lies below the undisturbed ground.
    """
    t = world.terrain
    ny, nx = ((n - 1) // step * step + 1 for n in t.shape)
    heights, nominal = t.heights[:ny, :nx], t.nominal[:ny, :nx]
    low = heights.copy()
    for dj in range(-(step // 2), step // 2 + 1):
        for di in range(-(step // 2), step // 2 + 1):
            low = np.minimum(low, np.roll(np.roll(heights, dj, 0), di, 1))
    low, nominal = low[::step, ::step], nominal[::step, ::step]
    my, mx = low.shape
    xs = t.x0 + np.arange(mx) * t.resolution * step
    ys = t.y0 + np.arange(my) * t.resolution * step
    xx, yy = np.meshgrid(xs, ys)
    vertices = np.column_stack([xx.ravel(), yy.ravel(), low.ravel()]).astype(np.float32)
    idx = np.arange(mx * my).reshape(my, mx)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    faces = np.concatenate(
        [np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)]
    ).astype(np.uint32)
    drop = np.clip((nominal - low).ravel() / 0.3, 0.0, 1.0)
    base = np.array(world.spec.terrain.color) * 255
    light = 0.85 + 0.3 * np.clip((low - low.mean()).ravel(), -0.5, 0.5)
    rgb = np.clip(base[None, :] * light[:, None] * (1 - 0.75 * drop[:, None]), 0, 255)
    colours = np.column_stack([rgb, np.full(len(rgb), 255)]).astype(np.uint8)
    return trimesh.Trimesh(vertices=vertices, faces=faces, vertex_colors=colours, process=False)


def _matte_glb(mesh: trimesh.Trimesh) -> bytes:
    """GLB of a vertex-coloured mesh with a matte material.

    trimesh writes no material for vertex colours, and glTF's default one is fully metallic,
    which renders black without an environment map.
    """
    glb = mesh.export(file_type="glb")
    n = int.from_bytes(glb[12:16], "little")
    doc = json.loads(glb[20 : 20 + n])
    doc["materials"] = [{"pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 1.0}}]
    for prim in doc["meshes"][0]["primitives"]:
        prim["material"] = 0
    chunk = json.dumps(doc, separators=(",", ":")).encode()
    chunk += b" " * (-len(chunk) % 4)
    rest = glb[20 + n :]
    header = (
        b"glTF"
        + (2).to_bytes(4, "little")
        + (12 + 8 + len(chunk) + len(rest)).to_bytes(4, "little")
    )
    return header + len(chunk).to_bytes(4, "little") + b"JSON" + chunk + rest


def _boxes_mesh(model, prefix: str) -> trimesh.Trimesh:  # noqa: ANN001 (mujoco.MjModel)
    parts = []
    for i in range(model.ngeom):
        name = model.geom(i).name
        if not name.startswith(prefix):
            continue
        box = trimesh.creation.box(extents=2 * model.geom_size[i])
        transform = trimesh.transformations.quaternion_matrix(model.geom_quat[i])  # w, x, y, z
        transform[:3, 3] = model.geom_pos[i]
        box.apply_transform(transform)
        parts.append(box)
    return trimesh.util.concatenate(parts)


def _guideline_mesh(model) -> trimesh.Trimesh:  # noqa: ANN001
    parts = []
    for i in range(model.nmesh):
        if not model.mesh(i).name.startswith("guideline_"):
            continue
        va, vn = model.mesh_vertadr[i], model.mesh_vertnum[i]
        fa, fn = model.mesh_faceadr[i], model.mesh_facenum[i]
        parts.append(
            trimesh.Trimesh(
                vertices=model.mesh_vert[va : va + vn],
                faces=model.mesh_face[fa : fa + fn],
                process=False,
            )
        )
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


def build_scene(server: viser.ViserServer, world: BuiltWorld, model) -> RobotHandles:  # noqa: ANN001
    """Replace the scene with `world`; returns the handles that follow the robot."""
    scene = server.scene
    scene.reset()
    scene.set_up_direction("+z")
    # Cheap lighting: browsers without a GPU render in software, where shadows and image-based
    # lighting cost seconds a frame.
    scene.configure_environment_map(None)
    scene.configure_default_lights(enabled=False, cast_shadow=False)
    scene.add_light_ambient("/light/ambient", intensity=1.2)
    scene.add_light_directional("/light/sun", intensity=1.8, position=(-10.0, -6.0, 30.0))
    scene.add_glb("/terrain", _matte_glb(_terrain_mesh(world)), **_NO_SHADOW)
    walls = _boxes_mesh(model, "wall_")
    scene.add_mesh_simple(
        "/wall",
        walls.vertices,
        walls.faces,
        color=tuple(int(255 * c) for c in world.spec.route.wall_color),
        flat_shading=True,
        **_NO_SHADOW,
    )
    guide = _guideline_mesh(model)
    scene.add_mesh_simple(
        "/guideline",
        guide.vertices,
        guide.faces,
        color=tuple(int(255 * c) for c in world.spec.guideline.color),
        **_NO_SHADOW,
    )
    frames = _add_robot(server)
    return RobotHandles(frames, "/trail")
