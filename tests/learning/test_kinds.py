"""The controller kinds are one table: its names are written out nowhere else."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from rdlnav.learning.kinds import CONTROLLER_KINDS, KINDS, kind_spec

REPO = Path(__file__).resolve().parents[2]
OWNER = REPO / "backend" / "rdlnav" / "learning" / "kinds.py"


def test_kind_names_are_written_out_only_in_the_table() -> None:
    names = "|".join(re.escape(k) for k in CONTROLLER_KINDS)
    quoted = re.compile(rf"""["']({names})["']""")
    sources = [*(REPO / "backend").rglob("*.py"), *(REPO / "frontend").rglob("*.[jh]*")]
    found = [
        f"{p.relative_to(REPO)}:{n}: {line.strip()}"
        for p in sources
        if p != OWNER and "migrations" not in p.parts
        for n, line in enumerate(p.read_text().splitlines(), 1)
        if quoted.search(line)
    ]
    assert not found, "controller kinds written out outside kinds.py:\n" + "\n".join(found)


def test_the_table_and_the_literal_agree() -> None:
    assert tuple(KINDS) == CONTROLLER_KINDS
    assert all(kind_spec(k).name == k for k in CONTROLLER_KINDS)


def test_an_unknown_kind_names_the_choices() -> None:
    try:
        kind_spec("lstm")
    except ValueError as e:
        assert "lstm" in str(e) and all(k in str(e) for k in CONTROLLER_KINDS)
    else:
        raise AssertionError("an unknown kind was accepted")


def test_the_table_loads_no_torch() -> None:
    code = (
        "import sys; import rdlnav.learning.kinds, rdlnav.learning.drivers; "
        "sys.exit('torch' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
