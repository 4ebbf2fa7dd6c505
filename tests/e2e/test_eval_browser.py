"""The evaluation page in a real headless Chromium: start an evaluation on two worlds, see
Table I fill in."""

from __future__ import annotations

import json
from pathlib import Path

from playwright.sync_api import Page

from tests.conftest import get_json, serving, write_world
from tests.e2e.browser import chromium


def test_evaluate_from_the_browser(tmp_path: Path, db_url: str) -> None:
    db, world = db_url, write_world(tmp_path)
    with serving(db=db, world=world, home=tmp_path) as base:
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1500, "height": 1100})
            page.goto(f"{base}/eval")
            page.wait_for_selector("#worlds input[value='gen:101']")
            page.wait_for_selector("#board td")  # the board loads apart from the worlds
            empty_board = page.eval_on_selector("#board td", "td => td.colSpan")
            page.uncheck("#worlds input[value=test]")
            page.check("#worlds input[value=tiny]")
            page.check("#worlds input[value='gen:101']")
            page.fill("#starts", "0, 1")
            page.fill("#steps", "20")
            page.click("#start")
            page.wait_for_function(
                "document.querySelector('#message').textContent.startsWith('evaluation job')"
            )
            page.select_option("#table-world", "tiny")
            # The job ends, Table I shows the expert's column and the figure loads.
            page.wait_for_function(
                "document.querySelector('#job-status').textContent.startsWith('succeeded')",
                timeout=120_000,
            )
            page.wait_for_function(
                "[...document.querySelectorAll('#table-one th')]"
                ".some(th => th.textContent === 'Expert (2 runs × 20 steps)')",
                timeout=20_000,
            )
            page.wait_for_function(
                "[...document.querySelectorAll('#figures img')].some(i => i.naturalWidth > 500)",
                timeout=20_000,
            )
            first_row = page.inner_text("#table-one tbody tr")
            board = page.inner_text("#board")
            board_heads = page.eval_on_selector_all(
                "th[data-row]", "ths => ths.map(t => t.textContent)"
            )
            caveat = page.inner_text("#caveat") if page.is_visible("#caveat") else ""
        jobs = get_json(f"{base}/api/jobs")
    assert empty_board == 11, "the leaderboard's empty row spans all its columns"
    assert first_row.startswith("Falling and losing balance (events)")
    assert board_heads == ["falls (events)", "too near (steps)", "lost (events)"]
    assert caveat.startswith("Caveat: Steps per run: Expert 20; the paper's runs are 1,800")
    assert "not comparable" in caveat
    assert "expert-tiny+gen-101-at0_1-x20" not in board and "expert" in board and "2 × 20" in board
    assert [(j["kind"], j["status"]) for j in jobs] == [("eval", "succeeded")]
    assert jobs[0]["params"]["worlds"] == ["tiny", "gen:101"]
    assert jobs[0]["params"]["starts"] == [0, 1]
    assert jobs[0]["result"]["world"] == "tiny+gen-101"


def _table(columns: list[tuple[str, str]]) -> dict:
    """A Table I document with one row, in the shape GET /api/evaluations/table returns."""
    cells = {key: {"mean": 1.0, "std": 0.5, "paper": 3} for key, _ in columns}
    cells[columns[0][0]] |= {"ci": [0.4, 1.6]}
    return {
        "table": {
            "columns": [{"key": key, "label": label} for key, label in columns],
            "rows": [{"key": "falling", "label": "Falling", "cells": cells}],
            "runs": {key: 2 for key, _ in columns},
        },
        "claim": {"holds": None, "checks": [], "why": "more evaluations"},
        "evaluations": [],
        "groups": [],
        "leaderboard": [],
    }


def _world(table: dict) -> dict:
    """One world's entry of the table document's per_world: the table and a failed claim."""
    check = {"check": "RDL falls less than Basic SDL beyond the spread", "holds": False}
    return {"table": table, "claim": {"holds": False, "checks": [check | {"p_value": 0.484}]}}


def test_the_papers_numbers_stand_beside_the_papers_kinds(tmp_path: Path, db_url: str) -> None:
    with serving(db=db_url, world=write_world(tmp_path), home=tmp_path) as base:
        kinds = get_json(f"{base}/api/kinds")
        paper = next(k for k in kinds if k["paper"])
        ours = next(k for k in kinds if not k["paper"])
        doc = _table([(paper["kind"], paper["label"]), (ours["kind"], ours["label"])])
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1500, "height": 1100})
            page.route(
                "**/api/evaluations/table?*",
                lambda route: route.fulfill(content_type="application/json", body=json.dumps(doc)),
            )
            page.goto(f"{base}/eval")
            page.wait_for_selector("#table-one tbody tr")
            heads = page.eval_on_selector_all("#table-one th", "ths => ths.map(t => t.textContent)")
            cells = page.eval_on_selector_all("#table-one td", "tds => tds.map(t => t.textContent)")
            caveat_shown = page.is_visible("#caveat")
            worlds_shown = page.is_visible("#worlds-card")
            page.wait_for_selector("#jobs td.empty-row")
            no_jobs = page.eval_on_selector("#jobs td", "td => [td.textContent, td.colSpan]")
    assert no_jobs == ["no evaluations yet: choose a model and worlds, then Start evaluation", 6]
    assert not caveat_shown, "no caveat where the table says none"
    assert not worlds_shown, "no per-world table without evaluations on several worlds"
    assert heads == [
        "failure (mean ± std [95% CI] per run)",
        f"{paper['label']} (2 runs)",
        f"{paper['label']} paper",
        f"{ours['label']} (2 runs)",
    ]
    assert cells == ["Falling", "1.0 ± 0.5 [0.4, 1.6]", "3", "1.0 ± 0.5"]


def test_every_column_fits_1024_px_and_short_runs_carry_the_caveat(
    tmp_path: Path, db_url: str
) -> None:
    with serving(db=db_url, world=write_world(tmp_path), home=tmp_path) as base:
        kinds = get_json(f"{base}/api/kinds")
        doc = _table([(k["kind"], k["label"]) for k in kinds] + [("expert", "Expert")])
        doc["table"]["steps"] = {c["key"]: [200] for c in doc["table"]["columns"]}
        doc["table"]["caveat"] = "Steps per run: every column 200; the paper's runs are 1,800."
        doc["world"] = "test"
        doc["per_world"] = {w: _world(doc["table"]) for w in ("test", "gen-101", "pooled")}
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1024, "height": 700})
            page.route(
                "**/api/evaluations/table?*",
                lambda route: route.fulfill(content_type="application/json", body=json.dumps(doc)),
            )
            page.goto(f"{base}/eval")
            page.wait_for_selector("#table-one tbody tr")
            page.wait_for_selector("#caveat", state="visible")
            caveat = page.inner_text("#caveat")
            first_head = page.inner_text("#table-one th:nth-child(2)")
            page.wait_for_selector("#worlds-card", state="visible")
            world_heads = page.eval_on_selector_all(
                "#per-world th", "ths => ths.map(t => t.textContent)"
            )
            world_row = page.inner_text("#per-world tbody tr")
            world_claims = page.inner_text("#world-claims")
            sideways = page.evaluate(
                "document.documentElement.scrollWidth > document.documentElement.clientWidth"
            )
    assert caveat == "Caveat: Steps per run: every column 200; the paper's runs are 1,800."
    assert first_head == f"{kinds[0]['label']} (2 runs × 200 steps)"
    assert world_heads[2:] == ["test (shown above)", "gen-101", "all worlds pooled"]
    assert world_row.split("\t") == [kinds[0]["label"], "Falling", *["1.0 ± 0.5 [0.4, 1.6]"] * 3]
    assert "gen-101: ✘ RDL falls less than Basic SDL beyond the spread (p = 0.484)" in world_claims
    assert not sideways, "the evaluation page scrolls sideways at 1024 px"


def test_a_fresh_install_shows_the_shipped_reproduction(tmp_path: Path, db_url: str) -> None:
    from rdlnav.learning import list_models
    from rdlnav.settings import Settings

    settings = Settings()
    committed, shipped = settings.reference_dir, settings.shipped_models_dir
    newest = next(m.id for m in list_models(shipped) if m.kind != "autoencoder")
    doc = json.loads((committed / "results.json").read_text())
    rdl = next(r for r in doc["table"]["rows"] if r["key"] == "falling")["cells"]["rdl"]
    rdl_cell = f"{rdl['mean']:.1f} ± {rdl['std']:.1f} [{rdl['ci'][0]:.1f}, {rdl['ci'][1]:.1f}]"
    errors: list[str] = []
    world = write_world(tmp_path)
    with serving(
        db=db_url, world=world, home=tmp_path, reference=committed, shipped=shipped
    ) as base:
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1440, "height": 900})
            page.on("console", lambda m: m.type == "error" and errors.append(m.text))
            page.on("response", lambda r: r.status >= 400 and errors.append(f"{r.status} {r.url}"))
            page.goto(f"{base}/eval")
            page.wait_for_selector("#reference-note", state="visible")
            note = page.inner_text("#reference-note")
            controller = page.input_value("#model")
            source = page.eval_on_selector("#table-source", "s => s.selectedOptions[0].textContent")
            heads = page.eval_on_selector_all("#table-one th", "ths => ths.map(t => t.textContent)")
            falls = page.eval_on_selector_all(
                "#table-one tbody tr:first-child td", "tds => tds.map(t => t.textContent)"
            )
            page.wait_for_selector("#beyond-card", state="visible")
            beyond = page.inner_text("#beyond tbody")
            targets = page.inner_text("#targets")
            page.wait_for_function(
                "[...document.querySelectorAll('#figures img')].length === "
                f"{len(doc['figures'])} && [...document.querySelectorAll('#figures img')]"
                ".every(i => i.complete && i.naturalWidth > 500)",
                timeout=20_000,
            )
            # This install's own evaluations: none yet, and no reference beside them.
            page.select_option("#table-source", index=0)
            page.wait_for_selector("#reference-note", state="hidden")
            own = page.inner_text("#table-one tbody")
            beyond_hidden = not page.is_visible("#beyond-card")
            # Another world than the reference's, from the reference: none of it is offered.
            page.select_option("#table-source", index=1)
            page.wait_for_selector("#reference-note", state="visible")
            page.select_option("#table-world", "tiny")
            page.wait_for_function("document.querySelector('#table-source').length === 1")
            tiny_hidden = not page.is_visible("#reference-note") and not page.is_visible(
                "#beyond-card"
            )
            # Back on the Test world, still unevaluated here: the reference again.
            page.select_option("#table-world", "test")
            page.wait_for_selector("#beyond-card", state="visible")
            # An evaluation of this install's ends while the reference is shown: its own table.
            page.select_option("#model", "expert")
            page.fill("#starts", "0")
            page.fill("#steps", "20")
            page.click("#start")
            expert = (
                "[...document.querySelectorAll('#table-one th')]"
                ".some(th => th.textContent === 'Expert (1 runs × 20 steps)')"
            )
            page.wait_for_function(expert, timeout=120_000)
            after_job = _source_state(page)
            # Reloaded with an evaluation of its own on the Test world: that, not the reference.
            page.reload()
            page.wait_for_function(expert, timeout=20_000)
            page.wait_for_timeout(500)
            after_reload = _source_state(page)
    assert controller == newest, "the form offers the newest model: on a fresh install, shipped"
    assert "Reference, not this machine's numbers" in note
    assert f"in {round(doc['timings_s']['total'] / 60)} minutes" in note
    assert source == "the reproduction shipped with rdlnav (reference)"
    assert f"RDL ({doc['table']['runs']['rdl']} runs × 1800 steps)" in heads
    assert rdl_cell in falls
    assert "best on validation" in beyond and "RDL" in beyond and "MLP-LSTM" in beyond
    assert "RDL after DAgger, its targets" in targets
    for check in doc["dagger_targets"]["checks"]:
        assert check["check"] in targets
    assert "no evaluations on this world yet" in own and beyond_hidden
    assert tiny_hidden
    own_shown = {"chosen": 0, "offered": 2, "note": False, "beyond": False}
    assert after_job == own_shown, "an evaluation that ends shows this install's own table"
    assert after_reload == own_shown, "the reference is not chosen over an own evaluation"
    assert not errors, errors


def _source_state(page: Page) -> dict:
    """Which source Table I shows, how many it offers and whether the reference is shown."""
    return page.evaluate(
        """() => ({chosen: document.querySelector('#table-source').selectedIndex,
                  offered: document.querySelector('#table-source').length,
                  note: !document.querySelector('#reference-note').hidden,
                  beyond: !document.querySelector('#beyond-card').hidden})"""
    )
