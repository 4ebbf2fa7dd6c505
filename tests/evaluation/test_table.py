"""Table I: the columns and rows, the paper's values beside ours, the claim check."""

from __future__ import annotations

from rdlnav.evaluation import check_claim, markdown_table, table_one
from rdlnav.evaluation.table import PAPER_STEPS, RIVALS, label
from rdlnav.learning.kinds import KINDS, METHOD, PAPER_KINDS
from rdlnav.sim.failures import FAILURE_KEYS


def _runs(falls: list[int], near: list[int]) -> list[dict]:
    return [
        {"failures": dict.fromkeys(FAILURE_KEYS, 0) | {"falling": f, "too_near_wall": n}}
        for f, n in zip(falls, near, strict=True)
    ]


def test_table_one_and_the_claim_check() -> None:
    table = table_one(
        {
            "sdl": _runs([12, 11, 13], [2, 3, 1]),
            "rdl": _runs([2, 1, 3], [2, 2, 2]),
            "mlp-lstm": _runs([15, 16, 14], [40, 50, 60]),
        }
    )
    assert [c["key"] for c in table["columns"]] == ["sdl", "rdl", "mlp-lstm"]
    falls = table["rows"][0]
    assert falls["key"] == "falling" and falls["cells"]["sdl"]["mean"] == 12.0
    assert falls["cells"]["sdl"]["std"] == 1.0 and falls["cells"]["rdl"]["paper"] == 1.6
    assert falls["cells"]["sdl"]["ci"] == [11.0, 13.0] and falls["cells"]["sdl"]["seeds"] == 3
    claim = check_claim(table)
    assert claim["holds"] is True
    # Falls: 3 seeds against 3, fully apart: 2 of the 20 splits; too near: equal means, p = 1.
    assert [c["p_value"] for c in claim["checks"]] == [0.1, 1.0, 0.1, 0.1]
    assert "permutation test p = 0.100 over 3 and 3 seeds" in claim["checks"][0]["detail"]
    md = markdown_table(table)
    row = (
        "| Falling and losing balance (events) | 12.0 ± 1.0 [11.0, 13.0] | 13 "
        "| 2.0 ± 1.0 [1.0, 3.0] | 1.6 |"
    )
    assert row in md and "| Too near to wall (steps) |" in md and "Caveat" not in md
    assert "[lo, hi] is the 95% bootstrap interval of the mean over seeds" in md
    # Overlapping spreads: the margin is not beyond the run-to-run spread.
    close = table_one(
        {
            "sdl": _runs([4, 1, 7], [0, 0, 0]),
            "rdl": _runs([2, 1, 3], [0, 0, 0]),
            "mlp-lstm": _runs([15, 16, 14], [0, 0, 0]),
        }
    )
    claim = check_claim(close)
    assert claim["holds"] is False
    assert [c["holds"] for c in claim["checks"]] == [False, True, True, True]
    assert check_claim(table_one({"rdl": _runs([1], [1])}))["holds"] is None


def test_columns_are_labelled_from_the_kinds_table() -> None:
    assert [label(k) for k in KINDS] == [s.label for s in KINDS.values()]
    assert label("expert") == "Expert" and label("other") == "other"
    assert RIVALS == tuple(k for k in PAPER_KINDS if k != METHOD) and len(RIVALS) == 2


def test_every_row_says_what_it_counts() -> None:
    table = table_one({"rdl": _runs([1], [1])})
    units = {r["key"]: r["unit"] for r in table["rows"]}
    assert units == {
        "falling": "events",
        "too_near_wall": "steps",
        "lost_trajectory": "events",
        "no_visible_trajectory": "steps",
        "too_far_wall": "steps",
    }
    assert all(r["label"].endswith(f"({r['unit']})") for r in table["rows"])


def test_runs_shorter_than_the_papers_carry_a_caveat() -> None:
    def runs(steps: int) -> list[dict]:
        return [r | {"steps": steps} for r in _runs([1, 2], [30, 40])]

    short = table_one({"rdl": runs(200), "expert": runs(PAPER_STEPS)})
    assert short["steps"] == {"rdl": [200], "expert": [PAPER_STEPS]}
    assert short["caveat"].startswith("Steps per run: RDL 200; the paper's runs are 1,800 steps.")
    assert "not comparable" in short["caveat"] and "Expert" not in short["caveat"]
    assert "**Caveat.** Steps per run: RDL 200" in markdown_table(short)
    full = table_one({"rdl": runs(PAPER_STEPS)})
    assert full["caveat"] is None
    assert markdown_table(full).endswith(f"Steps per run: {PAPER_STEPS}, as in the paper.")
    mixed = table_one({"rdl": runs(200) + runs(PAPER_STEPS)})
    assert mixed["caveat"].startswith("Steps per run: RDL 200 and 1800;")
