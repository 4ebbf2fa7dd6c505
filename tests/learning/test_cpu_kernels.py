"""Torch's, NumPy's and llvmpipe's CPU kernels are held to AVX2, so that a frame rendered and a
model trained here are the ones of another x86-64 machine; a user's own choice stands."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from rdlnav._numerics import PINS, _cpu_flags

# Imports rdlnav first, as every entry point does, then torch: the kernels torch then uses.
PROBE = f"""
import json, os, rdlnav, torch
env = {{k: os.environ.get(k) for k in {sorted(PINS)!r}}}
print(json.dumps({{"capability": torch.backends.cpu.get_cpu_capability(), "env": env}}))
"""


def _last_line(code: str, **env: str) -> str:
    """The last line `code` prints in a fresh interpreter with the pins unset, then `env`."""
    base = {k: v for k, v in os.environ.items() if k not in PINS}
    out = subprocess.run(
        [sys.executable, "-c", code],
        env=base | env,
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    ).stdout
    return out.strip().splitlines()[-1]


def _probe(**env: str) -> dict:
    return json.loads(_last_line(PROBE, **env))


@pytest.mark.skipif(not {"avx2", "fma"} <= _cpu_flags(), reason="this CPU has no AVX2")
def test_every_library_is_pinned_to_avx2() -> None:
    got = _probe()
    assert got["capability"] == "AVX2"
    assert got["env"] == PINS


# Renders the same 12 steps of a fixed drive and prints a digest of the depth and colour frames.
FRAMES = """
import hashlib, rdlnav
from rdlnav.sim import Simulation
from rdlnav.world import load_world
sim = Simulation(load_world("test"))
sim.reset(start=1)
h = hashlib.sha256()
for i in range(12):
    obs = sim.step(8.0 if i % 6 < 3 else -5.0)
    h.update(obs.depth.tobytes() + obs.rgb.tobytes())
print(h.hexdigest())
"""


def _frames(**env: str) -> str:
    return _last_line(FRAMES, **env)


@pytest.mark.skipif(not {"avx2", "fma"} <= _cpu_flags(), reason="this CPU has no AVX2")
def test_the_camera_frames_depend_on_the_instruction_set_llvmpipe_is_given() -> None:
    """Why llvmpipe is pinned: denied AVX (and with it FMA), it renders other depth and colour
    bits of the same scene; pinned, two processes render the same bits."""
    pinned = _frames()
    assert _frames() == pinned
    assert _frames(GALLIUM_OVERRIDE_CPU_CAPS="sse4.1") != pinned


def test_a_users_own_choice_is_left_alone() -> None:
    got = _probe(ATEN_CPU_CAPABILITY="default")
    assert got["capability"] == "DEFAULT"
    assert got["env"]["ATEN_CPU_CAPABILITY"] == "default"


@pytest.mark.skipif(not {"avx2", "fma"} <= _cpu_flags(), reason="this CPU has no AVX2")
def test_a_results_file_names_the_instruction_sets_its_numbers_came_from() -> None:
    from rdlnav.evaluation.results import environment

    env = environment()
    assert {"avx2", "fma"} <= set(env["cpu_signature"]["vector_flags"])
    assert env["cpu_signature"]["id"]
    assert env["torch_cpu_capability"] == "AVX2"
    assert env["cpu_kernel_pins"] == PINS
    # NumPy keeps its AVX2 targets and leaves its AVX-512 ones.
    assert "X86_V3" in env["numpy_simd"]
    assert "X86_V4" not in env["numpy_simd"]
