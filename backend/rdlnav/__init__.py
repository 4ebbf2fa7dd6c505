"""rdlnav: learn vision-based off-road navigation from demonstrations (the paper's RDL method)."""

from rdlnav import _gl

_gl.choose_backend()

__all__ = ["__version__"]
__version__ = "0.1.0"
