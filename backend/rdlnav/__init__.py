"""rdlnav: learn vision-based off-road navigation from demonstrations (the paper's RDL method)."""

from rdlnav import _gl, _numerics

_gl.choose_backend()
_numerics.pin_cpu_kernels()

__all__ = ["__version__"]
__version__ = "0.1.0"
