"""Driver names to controllers: the one place where "expert", "random", "keyboard" or
"model:ID|PATH" becomes something that drives. The CLI, evaluation and the live session all
come here. Importing this module loads no torch; choosing a model does."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from rdlnav.control import Controller, ExpertCfg, ExpertController, OutputMode, RandomWalkController

if TYPE_CHECKING:
    from rdlnav.world import BuiltWorld

__all__ = ["DRIVER_NAMES", "MODEL_PREFIX", "DriverError", "make_controller", "parse_driver"]

DRIVER_NAMES = ("keyboard", "expert", "random")  # the built-in drivers; models come as model:
MODEL_PREFIX = "model:"


class DriverError(ValueError):
    """A driver name that names no driver."""


def parse_driver(text: str, *, keyboard: bool = True) -> str:
    """`text` if it names a driver, else DriverError listing the choices."""
    names = DRIVER_NAMES if keyboard else tuple(n for n in DRIVER_NAMES if n != "keyboard")
    if text in names or (text.startswith(MODEL_PREFIX) and len(text) > len(MODEL_PREFIX)):
        return text
    raise DriverError(
        f"unknown driver {text!r}: choose one of {', '.join(names)} or {MODEL_PREFIX}ID"
    )


def make_controller(
    name: str,
    world: BuiltWorld,
    *,
    models_dir: Path,
    seed: int = 0,
    noise: float = 0.0,
    mode: OutputMode | None = None,
    keyboard: Controller | None = None,
    model_paths: bool = True,
) -> Controller:
    """The controller a driver name stands for.

    Args:
        name: a name from DRIVER_NAMES, or "model:" followed by a model id or folder.
        models_dir: where model ids are looked up.
        seed: the expert's noise and the random walk draw from it.
        noise: the expert's human-like mistakes, 0 (none) to 1.
        mode: learned models only: how the output becomes a command (default: the model's).
        keyboard: the controller that "keyboard" stands for (the live session's).
        model_paths: whether "model:" may name a folder; False for a name from the web app,
            which may name a model of models_dir by its id only.
    """
    parse_driver(name, keyboard=keyboard is not None)
    if name == "keyboard":
        assert keyboard is not None
        return keyboard
    if name == "expert":
        return ExpertController(world, ExpertCfg(noise=noise), seed=seed)
    if name == "random":
        return RandomWalkController(seed=seed)
    from rdlnav.learning.controller import load_controller

    return load_controller(
        name.removeprefix(MODEL_PREFIX), models_dir, mode=mode, allow_paths=model_paths
    )
