"""examples/gym_expert.py runs and prints the same failure totals as `rdlnav run`."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from rdlnav.cli import main as rdlnav_main

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "gym_expert.py"


def test_example_prints_the_failure_totals_of_rdlnav_run(
    tiny_world_path: Path, capsys: pytest.CaptureFixture
) -> None:
    spec = importlib.util.spec_from_file_location("gym_expert", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    args = ["--world", str(tiny_world_path), "--steps", "30", "--start", "1"]
    module.main([*args, "--driver", "random", "--seed", "2"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("30 steps, ")
    printed = {k: int(n) for k, n in (line.split() for line in lines[1:])}
    assert rdlnav_main(["run", *args, "--driver", "random", "--seed", "2", "--json"]) == 0
    run = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert printed == run["failures"] and sum(printed.values()) > 0
