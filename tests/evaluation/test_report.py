"""The report is written from results.json alone: the committed reproduction's again, exactly."""

from __future__ import annotations

import shutil
from pathlib import Path

from rdlnav.evaluation.report import rewrite_report

REPO = Path(__file__).resolve().parents[2]
COMMITTED = REPO / "docs" / "reproduction"


def test_the_committed_report_is_written_again_byte_for_byte(tmp_path: Path) -> None:
    shutil.copy(COMMITTED / "results.json", tmp_path)
    path = rewrite_report(tmp_path, worlds_dir=REPO / "worlds")
    assert path.read_text() == (COMMITTED / "REPORT.md").read_text()
