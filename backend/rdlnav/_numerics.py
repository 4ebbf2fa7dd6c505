"""Pin torch's CPU kernels to one instruction set before torch is imported anywhere.

Torch, MKL and oneDNN each pick their kernels by the CPU they find: AVX-512 where it exists,
AVX2 where not, and other code paths again on other vendors' chips. Vectorised kernels round
differently, so the same training on the same data gave other weights on another machine (an
LSTM's validation error, an autoencoder and with it a controller's falls). With every library
held to AVX2, which every x86-64 CPU of the last decade has, a model trained here is the model
trained anywhere. A variable the user has set is left alone; a CPU without AVX2 gets no pins.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

__all__ = ["PINS", "cpu_model", "pin_cpu_kernels"]

# torch's own kernels, MKL (conditional numerical reproducibility) and oneDNN.
PINS = {"ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "AVX2", "ONEDNN_MAX_CPU_ISA": "AVX2"}


def _cpu_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.partition(":")[2].split())
    return set()


def cpu_model() -> str:
    """The CPU's model name as the system states it (the platform's processor elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def pin_cpu_kernels() -> dict[str, str]:
    """Hold torch, MKL and oneDNN to AVX2 where the CPU has it; the pins now in force."""
    if platform.machine() in ("x86_64", "AMD64") and {"avx2", "fma"} <= _cpu_flags():
        for name, value in PINS.items():
            os.environ.setdefault(name, value)
    return {name: os.environ[name] for name in PINS if name in os.environ}
