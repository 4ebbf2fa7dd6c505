"""Compile a world file into MJCF: terrain tiles, wall, guideline and the robot.

The terrain is split into square heightfield tiles so that the camera renderer can skip the
tiles it cannot see: on a CPU rasteriser a single large heightfield costs its full vertex count
on every frame (about 80 ms for 60 x 45 m at 10 cm), a handful of visible tiles a few ms.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from rdlnav.world.route import Route, expand_fillets, offset_curve
from rdlnav.world.spec import WorldFileError, WorldSpec
from rdlnav.world.terrain import Terrain, generate_terrain

__all__ = [
    "BuiltWorld",
    "Cullable",
    "GUIDELINE_GROUP",
    "Tile",
    "build_world",
    "TILE_PREFIX",
    "ZNEAR_M",
    "ZFAR_M",
]

TILE_PREFIX = "terrain_"
# With statistic extent pinned to 1, znear and zfar below are in metres.
ZNEAR_M = 0.05
ZFAR_M = 40.0
_HFIELD_BASE_M = 0.5
_GUIDE_LIFT_M = 0.012
# Paint is drawn but has no collision; its own group lets ray casts (and tests) leave it out.
GUIDELINE_GROUP = 2
_GUIDE_STEP_M = 0.1
_PIECE_M = 4.0
_FOG_RGB = (0.74, 0.8, 0.87)


@dataclass(frozen=True, kw_only=True)
class Tile:
    """One heightfield tile: its geom name, its centre and half side, and its samples."""

    name: str
    cx: float
    cy: float
    half: float
    data: np.ndarray


@dataclass(frozen=True, kw_only=True)
class Cullable:
    """A static geom the camera may skip when its bounding circle is out of view."""

    name: str
    cx: float
    cy: float
    radius: float


@dataclass(frozen=True, kw_only=True)
class BuiltWorld:
    """A world ready to simulate: the validated spec, its geometry and its MJCF."""

    spec: WorldSpec
    path: Path | None
    route: Route
    terrain: Terrain
    tiles: tuple[Tile, ...]
    cullables: tuple[Cullable, ...]
    z_min: float
    z_max: float
    xml: str

    def compile(self) -> mujoco.MjModel:
        """A fresh MjModel with the heightfield samples filled in."""
        _warnings_to_stderr_only()
        model = mujoco.MjModel.from_xml_string(self.xml)
        span = self.z_max - self.z_min
        for tile in self.tiles:
            hid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_HFIELD, tile.name)
            adr, n = model.hfield_adr[hid], model.hfield_nrow[hid] * model.hfield_ncol[hid]
            model.hfield_data[adr : adr + n] = ((tile.data - self.z_min) / span).ravel()
        return model

    def start_pose(self, index: int) -> tuple[float, float, float]:
        """Start pose `index` (wrapped) as (x, y, yaw)."""
        start = self.spec.starts[index % len(self.spec.starts)]
        offset = start.offset_m or self.spec.route.desired_offset_m
        return self.route.pose_at(start.s, offset)


def _warnings_to_stderr_only() -> None:
    """MuJoCo appends its warnings to MUJOCO_LOG.TXT in the working folder unless told not to;
    they go to stderr, which is where a user of this program looks."""
    log = mujoco.MjLogConfig.get()
    if log.logto_file:
        log.logto_file = False
        log.set()


def _f(*values: float) -> str:
    return " ".join(f"{v:.5g}" for v in values)


def _densify(curves: tuple[np.ndarray, ...], step: float) -> tuple[np.ndarray, ...]:
    """Subdivide closed curves of equal vertex count alike, at most `step` apart on the first."""
    closed = [np.vstack([c, c[:1]]) for c in curves]
    pieces: list[list[np.ndarray]] = [[] for _ in curves]
    for k in range(len(curves[0])):
        n = max(1, math.ceil(np.linalg.norm(closed[0][k + 1] - closed[0][k]) / step))
        t = np.linspace(0, 1, n, endpoint=False)[:, None]
        for out, c in zip(pieces, closed, strict=True):
            out.append(c[k] + (c[k + 1] - c[k]) * t)
    return tuple(np.vstack(p) for p in pieces)


def _guideline_meshes(
    spec: WorldSpec, route: Route, terrain: Terrain
) -> list[tuple[str, str, Cullable]]:
    """Thin closed ribbons lying on the ground, in pieces about _PIECE_M long.

    Returns (vertex string, face string, bounding circle) per piece, for MJCF mesh assets.
    """
    g = spec.guideline
    inner = offset_curve(route, g.offset_m - g.width_m / 2)
    outer = offset_curve(route, g.offset_m + g.width_m / 2)
    inner, outer = _densify((inner, outer), _GUIDE_STEP_M)
    m = len(inner)
    per_piece = max(2, round(_PIECE_M / _GUIDE_STEP_M))
    pieces = []
    for start in range(0, m, per_piece):
        idx = [(start + i) % m for i in range(min(per_piece, m - start) + 1)]
        rows = []
        for i in idx:
            for p in (inner[i], outer[i]):
                z = terrain.height_at(p[0], p[1]) + _GUIDE_LIFT_M
                rows.append((p[0], p[1], z))
                rows.append((p[0], p[1], z - 0.01))
        faces = []
        for k in range(len(idx) - 1):
            a, b = (
                4 * k,
                4 * (k + 1),
            )  # per station: inner top, inner bottom, outer top, outer bottom
            faces += [
                (a, a + 2, b),
                (b, a + 2, b + 2),
                (a + 1, b + 1, a + 3),
                (b + 1, b + 3, a + 3),
                (a, b, a + 1),
                (b, b + 1, a + 1),
                (a + 2, a + 3, b + 2),
                (b + 2, a + 3, b + 3),
            ]
        faces += [(0, 1, 2), (1, 3, 2)]
        pts = np.array(rows)[:, :2]
        centre = pts.mean(axis=0)
        radius = float(np.max(np.hypot(*(pts - centre).T)))
        name = f"guideline_{len(pieces)}"
        pieces.append(
            (
                " ".join(_f(*r) for r in rows),
                " ".join(f"{a} {b} {c}" for a, b, c in faces),
                Cullable(name=name, cx=float(centre[0]), cy=float(centre[1]), radius=radius),
            )
        )
    return pieces


def _tiles(spec: WorldSpec, terrain: Terrain) -> tuple[Tile, ...]:
    c = max(1, round(spec.terrain.tile_m / terrain.resolution))
    ny, nx = terrain.shape
    half = c * terrain.resolution / 2
    tiles = []
    for j0 in range(0, ny - 1, c):
        for i0 in range(0, nx - 1, c):
            tiles.append(
                Tile(
                    name=f"{TILE_PREFIX}{i0 // c}_{j0 // c}",
                    cx=terrain.x0 + (i0 + c / 2) * terrain.resolution,
                    cy=terrain.y0 + (j0 + c / 2) * terrain.resolution,
                    half=half,
                    data=terrain.heights[j0 : j0 + c + 1, i0 : i0 + c + 1].copy(),
                )
            )
    return tuple(tiles)


def _wall_geoms(
    spec: WorldSpec, route: Route, terrain: Terrain, z_min: float
) -> tuple[list[ET.Element], list[Cullable]]:
    """Boxes whose inner face lies on the route line, at most _PIECE_M long each."""
    w = spec.route
    geoms, culls = [], []
    v = route.vertices
    for k in range(len(v)):
        p, q = v[k], v[(k + 1) % len(v)]
        pieces = max(1, math.ceil(float(np.hypot(*(q - p))) / _PIECE_M))
        for j in range(pieces):
            a, b = p + (q - p) * j / pieces, p + (q - p) * (j + 1) / pieces
            d = b - a
            length = float(np.hypot(*d))
            yaw = math.atan2(d[1], d[0])
            right = np.array([math.sin(yaw), -math.cos(yaw)])
            mid = (a + b) / 2 + right * w.wall_thickness / 2
            samples = [terrain.height_at(*(a + d * t)) for t in np.linspace(0, 1, 5)]
            bottom, top = z_min - 0.1, max(samples) + w.wall_height
            name = f"wall_{k}_{j}"
            geoms.append(
                ET.Element(
                    "geom",
                    {
                        "name": name,
                        "type": "box",
                        "rgba": _f(*w.wall_color, 1),
                        "size": _f(
                            length / 2 + w.wall_thickness / 2,
                            w.wall_thickness / 2,
                            (top - bottom) / 2,
                        ),
                        "pos": _f(mid[0], mid[1], (top + bottom) / 2),
                        "euler": _f(0, 0, yaw),
                    },
                )
            )
            culls.append(
                Cullable(
                    name=name,
                    cx=float(mid[0]),
                    cy=float(mid[1]),
                    radius=length / 2 + w.wall_thickness,
                )
            )
    return geoms, culls


def _merge_robot(root: ET.Element, robot_xml: Path) -> None:
    try:
        robot = ET.parse(robot_xml).getroot()
    except (OSError, ET.ParseError) as e:
        raise WorldFileError(f"{robot_xml}: cannot read the robot model: {e}") from None
    for section in ("default", "worldbody", "actuator", "sensor"):
        src = robot.find(section)
        if src is None:
            continue
        dst = root.find(section)
        if dst is None:
            dst = ET.SubElement(root, section)
        dst.extend(list(src))


def _skeleton(spec: WorldSpec, z_min: float, z_max: float) -> ET.Element:
    root = ET.Element("mujoco", {"model": f"rdlnav-{spec.name}"})
    ET.SubElement(root, "compiler", {"angle": "radian", "autolimits": "true"})
    ET.SubElement(root, "option", {"timestep": "0.005", "integrator": "implicitfast"})
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", {"offwidth": "640", "offheight": "480"})
    ET.SubElement(visual, "quality", {"shadowsize": "0", "offsamples": "0"})
    ET.SubElement(
        visual, "map", {"znear": _f(ZNEAR_M), "zfar": _f(ZFAR_M), "fogstart": "5", "fogend": "10"}
    )
    ET.SubElement(
        visual,
        "headlight",
        {"ambient": "0.35 0.35 0.35", "diffuse": "0.45 0.45 0.45", "specular": "0 0 0"},
    )
    ET.SubElement(visual, "rgba", {"fog": _f(*_FOG_RGB, 1), "haze": _f(*_FOG_RGB, 1)})
    cx, cy = spec.terrain.center
    ET.SubElement(root, "statistic", {"extent": "1", "center": _f(cx, cy, 0)})
    asset = ET.SubElement(root, "asset")
    ET.SubElement(
        asset,
        "texture",
        {
            "name": "skybox",
            "type": "skybox",
            "builtin": "gradient",
            "rgb1": "0.6 0.75 0.95",
            "rgb2": _f(*_FOG_RGB),
            "width": "32",
            "height": "32",
        },
    )
    col = spec.terrain.color
    ET.SubElement(
        asset,
        "texture",
        {
            "name": "ground",
            "type": "2d",
            "builtin": "flat",
            "mark": "random",
            "random": "0.15",
            "width": "128",
            "height": "128",
            "rgb1": _f(*col),
            "markrgb": _f(*(0.75 * c for c in col)),
        },
    )
    ET.SubElement(
        asset,
        "material",
        {
            "name": "ground",
            "texture": "ground",
            "texrepeat": _f(spec.terrain.tile_m, spec.terrain.tile_m),
            "specular": "0",
            "shininess": "0",
        },
    )
    ET.SubElement(root, "default")
    ET.SubElement(root, "worldbody")
    return root


def build_world(spec: WorldSpec, *, robot_xml: Path, path: Path | None = None) -> BuiltWorld:
    """Compile a validated world spec (and the robot model) into a BuiltWorld."""
    route = Route(expand_fillets(spec.route.points))  # a validated spec's route always builds
    terrain = generate_terrain(spec.terrain, route)
    z_min = float(terrain.heights.min()) - 0.01
    z_max = float(terrain.heights.max()) + 0.01
    tiles = _tiles(spec, terrain)
    root = _skeleton(spec, z_min, z_max)
    asset, world = root.find("asset"), root.find("worldbody")
    assert asset is not None and world is not None
    ET.SubElement(
        world,
        "light",
        {
            "directional": "true",
            "dir": "-0.3 -0.2 -1",
            "castshadow": "false",
            "diffuse": "0.55 0.55 0.55",
        },
    )
    culls = []
    for t in tiles:
        ET.SubElement(
            asset,
            "hfield",
            {
                "name": t.name,
                "nrow": str(t.data.shape[0]),
                "ncol": str(t.data.shape[1]),
                "size": _f(t.half, t.half, z_max - z_min, _HFIELD_BASE_M),
            },
        )
        ET.SubElement(
            world,
            "geom",
            {
                "name": t.name,
                "type": "hfield",
                "hfield": t.name,
                "pos": _f(t.cx, t.cy, z_min),
                "material": "ground",
            },
        )
        culls.append(Cullable(name=t.name, cx=t.cx, cy=t.cy, radius=t.half * math.sqrt(2)))
    walls, wall_culls = _wall_geoms(spec, route, terrain, z_min)
    world.extend(walls)
    culls += wall_culls
    for vert, face, cull in _guideline_meshes(spec, route, terrain):
        ET.SubElement(
            asset, "mesh", {"name": cull.name, "vertex": vert, "face": face, "inertia": "shell"}
        )
        ET.SubElement(
            world,
            "geom",
            {
                "name": cull.name,
                "type": "mesh",
                "mesh": cull.name,
                "contype": "0",
                "conaffinity": "0",
                "group": str(GUIDELINE_GROUP),
                "rgba": _f(*spec.guideline.color, 1),
            },
        )
        culls.append(cull)
    _merge_robot(root, robot_xml)
    xml = ET.tostring(root, encoding="unicode")
    return BuiltWorld(
        spec=spec,
        path=path,
        route=route,
        terrain=terrain,
        tiles=tiles,
        cullables=tuple(culls),
        z_min=z_min,
        z_max=z_max,
        xml=xml,
    )
