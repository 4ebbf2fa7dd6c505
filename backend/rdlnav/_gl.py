"""Choose MuJoCo's headless OpenGL backend before mujoco is imported anywhere."""

from __future__ import annotations

import ctypes.util
import os

__all__ = ["GLUnavailableError", "choose_backend", "require_gl"]

_HELP = (
    "No OpenGL library for headless rendering was found. On Debian or Ubuntu install EGL with "
    "Mesa: `apt-get install libegl1 libgl1-mesa-dri libgles2` (or OSMesa: `apt-get install "
    "libosmesa6`), or set MUJOCO_GL to a backend that works here."
)


class GLUnavailableError(RuntimeError):
    """Raised when no headless OpenGL backend can be found or started."""


def choose_backend() -> str | None:
    """Set MUJOCO_GL to egl (or osmesa) if the user has not chosen; returns the choice."""
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    for backend, lib in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(lib):
            os.environ["MUJOCO_GL"] = backend
            return backend
    return None


def require_gl() -> None:
    """Fail with one clear message when no backend is available."""
    if choose_backend() is None:
        raise GLUnavailableError(_HELP)
