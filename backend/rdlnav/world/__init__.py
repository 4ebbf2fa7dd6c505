"""Worlds: TOML world files, generated worlds, route geometry, terrain, and their compilation
to MJCF."""

from __future__ import annotations

from pathlib import Path

from rdlnav.settings import get_settings
from rdlnav.world.build import BuiltWorld, Tile, build_world
from rdlnav.world.check import world_problems
from rdlnav.world.generate import GENERATED_PREFIX, generate_world
from rdlnav.world.names import generated_seed, is_world_path, resolve_world_path
from rdlnav.world.route import Route
from rdlnav.world.spec import WorldFileError, WorldSpec, load_world_spec
from rdlnav.world.terrain import Terrain
from rdlnav.world.writer import world_toml

__all__ = [
    "GENERATED_PREFIX",
    "BuiltWorld",
    "Route",
    "Terrain",
    "Tile",
    "WorldFileError",
    "WorldSpec",
    "build_world",
    "generate_world",
    "generated_seed",
    "is_world_path",
    "list_worlds",
    "load_world",
    "load_world_spec",
    "resolve_world_path",
    "world_problems",
    "world_toml",
]


def load_world(world: str | Path, *, worlds_dir: Path | None = None) -> BuiltWorld:
    """Load a world by name (a file in worlds/, or gen:N) or by path, validated and compiled."""
    settings = get_settings()
    worlds_dir = worlds_dir or settings.worlds_dir
    path = resolve_world_path(world, worlds_dir)
    spec = load_world_spec(path)
    return build_world(spec, robot_xml=settings.robot_xml, path=path)


def list_worlds(worlds_dir: Path | None = None) -> list[str]:
    """Names of the world files in worlds/."""
    return sorted(p.stem for p in (worlds_dir or get_settings().worlds_dir).glob("*.toml"))
