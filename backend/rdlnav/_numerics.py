"""Pin the CPU kernels to one instruction set before torch, NumPy or OpenGL is loaded.

Torch, MKL and oneDNN each pick their kernels by the CPU they find: AVX-512 where it exists,
AVX2 where not, and other code paths again on other vendors' chips. Vectorised kernels round
differently, so the same training on the same data gave other weights on another machine (an
LSTM's validation error, an autoencoder and with it a controller's falls). The camera's images
depend on the CPU too: Mesa's llvmpipe compiles its rasteriser for the instruction set it finds
(this machine's frames, depth and colour, change when llvmpipe is denied AVX), and NumPy picks
AVX-512 variants of its functions at run time. With every library held to AVX2 and FMA, which
every x86-64 CPU of the last decade has, a frame rendered and a model trained here are the ones
rendered and trained anywhere. A variable the user has set is left alone; a CPU without AVX2
gets no pins.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

__all__ = ["PINS", "cpu_model", "cpu_signature", "numpy_simd", "pin_cpu_kernels"]

# torch's own kernels, MKL (conditional numerical reproducibility), oneDNN, Mesa's CPU
# detection ("avx" clears AVX-512 only and keeps AVX2 and FMA) and NumPy's run-time dispatch
# (its AVX-512 targets; X86_V3 is AVX2 with FMA).
PINS = {
    "ATEN_CPU_CAPABILITY": "avx2",
    "MKL_CBWR": "AVX2",
    "ONEDNN_MAX_CPU_ISA": "AVX2",
    "GALLIUM_OVERRIDE_CPU_CAPS": "avx",
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
}


def _cpuinfo() -> dict[str, str]:
    """The first processor's fields in /proc/cpuinfo (none where there is no such file)."""
    fields: dict[str, str] = {}
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return fields
    for line in text.splitlines():
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    return fields


def _cpu_flags() -> set[str]:
    return set(_cpuinfo().get("flags", "").split())


def cpu_model() -> str:
    """The CPU's model name as the system states it (the platform's processor elsewhere)."""
    return _cpuinfo().get("model name") or platform.processor() or "unknown"


def cpu_signature() -> dict[str, object]:
    """What tells two x86-64 CPUs apart for the kernels: family, model and stepping (the same
    model name covers several generations), and the vector instruction sets they offer."""
    fields = _cpuinfo()
    flags = fields.get("flags", "").split()
    vector = sorted(f for f in flags if f.startswith(("avx", "fma", "sse4")))
    ident = " ".join(f"{k} {fields[k]}" for k in ("cpu family", "model", "stepping") if k in fields)
    return {"id": ident or platform.processor() or "unknown", "vector_flags": vector}


def pin_cpu_kernels() -> dict[str, str]:
    """Hold torch, MKL, oneDNN, llvmpipe and NumPy to AVX2 where the CPU has it; the pins now
    in force. NumPy reads its variable when first imported, so this runs before it is."""
    if platform.machine() in ("x86_64", "AMD64") and {"avx2", "fma"} <= _cpu_flags():
        for name, value in PINS.items():
            os.environ.setdefault(name, value)
    return {name: os.environ[name] for name in PINS if name in os.environ}


def numpy_simd() -> list[str]:
    """The instruction sets NumPy's run-time dispatch uses here (its baseline and the targets
    found on this CPU and not disabled)."""
    from numpy._core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__

    return list(__cpu_baseline__) + [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
