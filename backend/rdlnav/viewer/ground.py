"""The ground of the 3D view: the terrain, and a skirt of earth that carries it to the horizon."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import trimesh

from rdlnav.world import BuiltWorld

__all__ = ["matte_glb", "skirt_mesh", "terrain_mesh"]

# How far the skirt reaches past the terrain's edge: a near ring where the terrain's colour
# fades into plain earth, and a far ring well past the fog, so the ground meets the sky.
_NEAR_RING_M = 12.0
_FAR_RING_M = 600.0
_EARTH_SHADE = 0.8


@dataclass(frozen=True, kw_only=True)
class _Grid:
    """The terrain as drawn: every `step`-th sample, each the lowest height of its block."""

    xs: np.ndarray
    ys: np.ndarray
    low: np.ndarray
    rgba: np.ndarray  # (ny, nx, 4) uint8


def _display_grid(world: BuiltWorld, step: int) -> _Grid:
    """Taking the lowest height of each block keeps holes smaller than the display grid."""
    t = world.terrain
    ny, nx = ((n - 1) // step * step + 1 for n in t.shape)
    heights, nominal = t.heights[:ny, :nx], t.nominal[:ny, :nx]
    r = step // 2
    padded = np.pad(heights, r, mode="edge")  # a block at the border reaches no further
    low = heights.copy()
    for dj in range(2 * r + 1):
        for di in range(2 * r + 1):
            low = np.minimum(low, padded[dj : dj + ny, di : di + nx])
    low, nominal = low[::step, ::step], nominal[::step, ::step]
    my, mx = low.shape
    xs = t.x0 + np.arange(mx) * t.resolution * step
    ys = t.y0 + np.arange(my) * t.resolution * step
    # Shaded by how far each vertex lies below the undisturbed ground: holes and pits show dark.
    drop = np.clip((nominal - low) / 0.3, 0.0, 1.0)
    base = np.array(world.spec.terrain.color) * 255
    light = 0.85 + 0.3 * np.clip(low - low.mean(), -0.5, 0.5)
    rgb = np.clip(base * light[..., None] * (1 - 0.75 * drop[..., None]), 0, 255)
    rgba = np.concatenate([rgb, np.full((my, mx, 1), 255)], axis=-1).astype(np.uint8)
    return _Grid(xs=xs, ys=ys, low=low, rgba=rgba)


def terrain_mesh(world: BuiltWorld, step: int = 2) -> trimesh.Trimesh:
    """The heightfield every `step` cells, for a browser that may render on the CPU."""
    g = _display_grid(world, step)
    my, mx = g.low.shape
    xx, yy = np.meshgrid(g.xs, g.ys)
    vertices = np.column_stack([xx.ravel(), yy.ravel(), g.low.ravel()]).astype(np.float32)
    idx = np.arange(mx * my).reshape(my, mx)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    faces = np.concatenate(
        [np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)]
    ).astype(np.uint32)
    colours = g.rgba.reshape(-1, 4)
    return trimesh.Trimesh(vertices=vertices, faces=faces, vertex_colors=colours, process=False)


def _edge_loop(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(row, column) of the grid's border samples, counter-clockwise seen from above."""
    my, mx = shape
    cols = np.arange(mx)
    rows = np.arange(my)
    j = np.concatenate([np.zeros(mx - 1), rows[:-1], np.full(mx - 1, my - 1), rows[:0:-1]])
    i = np.concatenate([cols[:-1], np.full(my - 1, mx - 1), cols[:0:-1], np.zeros(my - 1)])
    return j.astype(int), i.astype(int)


def skirt_mesh(world: BuiltWorld, step: int = 2) -> trimesh.Trimesh:
    """Flat earth from the terrain's border out past the horizon, joined to it without a seam.

    Its inner ring is the terrain's border, height and colour; past that it lies at the
    border's mean height in a plain earth colour, so neither an edge nor a void shows.
    """
    g = _display_grid(world, step)
    j, i = _edge_loop(g.low.shape)
    inner = np.column_stack([g.xs[i], g.ys[j], g.low[j, i]])
    centre = np.array([(g.xs[0] + g.xs[-1]) / 2, (g.ys[0] + g.ys[-1]) / 2])
    flat = float(inner[:, 2].mean())
    half = min(g.xs[-1] - g.xs[0], g.ys[-1] - g.ys[0]) / 2
    rings = [inner]
    for reach in (_NEAR_RING_M, _FAR_RING_M):
        xy = centre + (inner[:, :2] - centre) * (1 + reach / half)
        rings.append(np.column_stack([xy, np.full(len(xy), flat)]))
    earth = np.append(np.array(world.spec.terrain.color) * 255 * _EARTH_SHADE, 255)
    colours = np.vstack([g.rgba[j, i], np.tile(earth, (2 * len(inner), 1))]).astype(np.uint8)
    n = len(inner)
    k = np.arange(n)
    faces = []
    for r in range(len(rings) - 1):
        a, a1 = r * n + k, r * n + (k + 1) % n  # this ring
        b, b1 = a + n, a1 + n  # the next ring out
        faces += [np.column_stack([a, b1, a1]), np.column_stack([a, b, b1])]
    mesh = trimesh.Trimesh(
        vertices=np.vstack(rings).astype(np.float32),
        faces=np.vstack(faces).astype(np.uint32),
        vertex_colors=colours,
        process=False,
    )
    # Lit as level ground: its long thin faces, shaded each by its own slight tilt, would
    # streak outwards from every bump of the border.
    mesh.vertex_normals = np.tile([0.0, 0.0, 1.0], (len(mesh.vertices), 1))
    return mesh


def matte_glb(mesh: trimesh.Trimesh) -> bytes:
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
