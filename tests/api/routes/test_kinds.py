"""GET /api/kinds: the kinds table as the training page reads it."""

from __future__ import annotations

from pathlib import Path

from fastapi.testclient import TestClient

from rdlnav.api import create_app
from rdlnav.learning.kinds import KINDS, PAPER_KINDS
from tests.clients import app_cfg


def test_kinds_follow_the_table(tmp_path: Path) -> None:
    client = TestClient(create_app(app_cfg(world="tiny", db=tmp_path / "x.db")))  # no lifespan
    kinds = client.get("/api/kinds").json()
    assert [k["kind"] for k in kinds] == list(KINDS)
    assert [k["kind"] for k in kinds if k["paper"]] == list(PAPER_KINDS)
    rdl = next(k for k in kinds if k["kind"] == "rdl")
    assert rdl == {"kind": "rdl", "label": "RDL", "help": KINDS["rdl"].help, "paper": True}
