"""Torch's CPU kernels are held to AVX2, so that a model trained here is the model trained on
another x86-64 machine; a user's own choice stands."""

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


def _probe(**env: str) -> dict:
    base = {k: v for k, v in os.environ.items() if k not in PINS}
    out = subprocess.run(
        [sys.executable, "-c", PROBE],
        env=base | env,
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.skipif(not {"avx2", "fma"} <= _cpu_flags(), reason="this CPU has no AVX2")
def test_every_library_is_pinned_to_avx2() -> None:
    got = _probe()
    assert got["capability"] == "AVX2"
    assert got["env"] == PINS


def test_a_users_own_choice_is_left_alone() -> None:
    got = _probe(ATEN_CPU_CAPABILITY="default")
    assert got["capability"] == "DEFAULT"
    assert got["env"]["ATEN_CPU_CAPABILITY"] == "default"
