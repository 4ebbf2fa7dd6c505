"""World names: a file in worlds/, a path to a world file, or `gen:N`, generated world N."""

from __future__ import annotations

import getpass
import os
import re
import tempfile
from pathlib import Path

from rdlnav.world.generate import GENERATED_PREFIX, MAX_SEED, generate_world
from rdlnav.world.spec import WorldFileError
from rdlnav.world.writer import world_toml

__all__ = ["generated_dir", "generated_seed", "is_world_path", "resolve_world_path"]

_SEED = re.compile(r"[0-9]{1,10}")


def generated_seed(world: str | Path) -> int | None:
    """N for a name `gen:N`, None for any other name; a bad N is refused naming the name."""
    name = str(world)
    if not name.startswith(GENERATED_PREFIX):
        return None
    text = name[len(GENERATED_PREFIX) :]
    if not _SEED.fullmatch(text) or int(text) > MAX_SEED:
        raise WorldFileError(
            f"world {name!r}: a generated world is named {GENERATED_PREFIX}N, N a whole "
            f"number from 0 to {MAX_SEED} (for example {GENERATED_PREFIX}101)"
        )
    return int(text)


def generated_dir() -> Path:
    """Where generated worlds are written as world files for the code that takes a path."""
    return Path(tempfile.gettempdir()) / f"rdlnav-{getpass.getuser()}" / "worlds"


def _materialise(seed: int) -> Path:
    """The world file of generated world `seed`, written afresh wherever it differs."""
    text = world_toml(generate_world(seed))
    folder = generated_dir()
    path = folder / f"gen-{seed}.toml"
    try:
        if path.is_file() and path.read_text(encoding="utf-8") == text:
            return path
        folder.mkdir(parents=True, exist_ok=True)
        part = folder / f".gen-{seed}.{os.getpid()}.part"
        part.write_text(text, encoding="utf-8")
        os.replace(part, path)  # atomic: processes that resolve at once read a whole file
    except OSError as e:
        raise WorldFileError(f"world {GENERATED_PREFIX}{seed}: cannot write {path}: {e}") from e
    return path


def is_world_path(world: str | Path) -> bool:
    """Whether `world` is taken as a path to a world file (it ends in .toml or names a
    folder), not as the name of a world in worlds/."""
    candidate = Path(world)
    return candidate.suffix == ".toml" or candidate.parent != Path(".")


def resolve_world_path(world: str | Path, worlds_dir: Path) -> Path:
    """The world file of a name in worlds_dir (`train`, `test`), of `gen:N`, or a path."""
    seed = generated_seed(world)
    if seed is not None:
        return _materialise(seed)
    candidate = Path(world)
    if is_world_path(world):
        if not candidate.is_file():
            raise WorldFileError(f"{candidate}: no such world file")
        return candidate
    named = worlds_dir / f"{world}.toml"
    if named.is_file():
        return named
    known = sorted(p.stem for p in worlds_dir.glob("*.toml"))
    raise WorldFileError(
        f"unknown world {str(world)!r}: known worlds in {worlds_dir} are {known}, "
        f"and {GENERATED_PREFIX}N makes generated world N"
    )
