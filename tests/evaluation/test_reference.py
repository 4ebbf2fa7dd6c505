"""The shipped reproduction as the evaluation page's reference: what it reads from the
committed results, and how the API answers where there is none or it is broken."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from rdlnav.api import create_app
from rdlnav.evaluation.reference import (
    BadReference,
    NoReference,
    load_reference,
    reference_figure,
)
from rdlnav.settings import Settings
from tests.clients import app_cfg
from tests.conftest import write_world

COMMITTED = Settings().reference_dir


def _results() -> dict:
    return json.loads((COMMITTED / "results.json").read_text())


def test_the_committed_reproduction_is_the_reference() -> None:
    doc, ref = _results(), load_reference(COMMITTED)
    assert ref["table"] == doc["table"] and ref["claim"] == doc["claim"]
    assert ref["world"] == doc["config"]["test_world"]
    assert ref["created_at"] == doc["created_at"]
    assert ref["minutes"] == round(doc["timings_s"]["total"] / 60)
    assert str(doc["environment"]["cpu_count"]) in ref["machine"]
    assert [f["id"] for f in ref["figures"]] == list(doc["figures"])
    for f in ref["figures"]:
        assert reference_figure(COMMITTED, f["id"]).read_bytes()[:4] == b"\x89PNG"
    assert ref["targets"]["checks"] == doc["dagger_targets"]["checks"]


def test_the_reference_dagger_rows_are_the_reports() -> None:
    doc, beyond = _results(), load_reference(COMMITTED)["beyond"]
    test_world = doc["config"]["test_world"]
    assert beyond["worlds"] == [test_world, "generated (pooled)"]
    assert len(beyond["rows"]) == len(doc["dagger"])
    for row, source in zip(beyond["rows"], doc["dagger"], strict=True):
        assert row["controller"] == source["controller"]
        summary = source["worlds"][test_world]
        cell = row["worlds"][test_world]["falling"]
        assert cell["mean"] == summary["mean"]["failures"]["falling"]
        assert cell["ci"] == summary["ci"]["failures"]["falling"]
        pooled = source["worlds"].get("generated (pooled)")
        assert (row["worlds"]["generated (pooled)"] is None) == (pooled is None)
    chosen = next(r for r in beyond["rows"] if r["controller"] == "rdl" and "best" in r["round"])
    rounds = doc["dagger_targets"]["chosen"]
    assert chosen["round"] == "best on validation (" + ", ".join(map(str, rounds)) + ")"


def test_a_folder_without_results_or_with_broken_ones_says_so(tmp_path: Path) -> None:
    with pytest.raises(NoReference, match="does not exist"):
        load_reference(tmp_path)
    (tmp_path / "results.json").write_text("{not json")
    with pytest.raises(BadReference, match="results.json is not a reproduction's results"):
        load_reference(tmp_path)
    (tmp_path / "results.json").write_text(json.dumps({"table": {}, "claim": {}}))
    with pytest.raises(BadReference, match="lacks config, created_at, timings_s, environment"):
        load_reference(tmp_path)


def test_results_with_the_keys_but_not_their_contents_say_so(tmp_path: Path) -> None:
    doc = _results()
    doc["timings_s"] = {}
    (tmp_path / "results.json").write_text(json.dumps(doc))
    with pytest.raises(BadReference, match="not a full reproduction's results: KeyError\\('total'"):
        load_reference(tmp_path)
    doc = _results() | {"dagger": [{"controller": "rdl", "round": 1}]}
    (tmp_path / "results.json").write_text(json.dumps(doc))
    with pytest.raises(BadReference, match="KeyError\\('worlds'\\)"):
        load_reference(tmp_path)


def test_a_figure_outside_the_folder_or_missing_is_refused(tmp_path: Path) -> None:
    folder = tmp_path / "reproduction"
    folder.mkdir()
    (tmp_path / "outside.png").write_bytes(b"\x89PNG secret")
    (folder / "figures").mkdir()
    (folder / "figures" / "link.png").symlink_to(tmp_path / "outside.png")
    doc = _results()
    doc["figures"] = {
        "evil": "../outside.png",
        "linked": "figures/link.png",
        "gone": "figures/gone.png",
        "odd": 3,
    }
    (folder / "results.json").write_text(json.dumps(doc))
    for name in ("evil", "linked", "gone"):
        with pytest.raises(BadReference, match=f"figure '{name}' is missing"):
            reference_figure(folder, name)
    with pytest.raises(BadReference, match="no figure 'odd'"):
        reference_figure(folder, "odd")
    urls = [f["url"] for f in load_reference(folder)["figures"]]
    assert "/api/evaluations/reference/figures/evil.png" in urls


@pytest.fixture
def reference_app(tmp_path: Path) -> tuple[TestClient, Path]:
    """An app whose reference is a copy of the committed reproduction (a test may break it)."""
    tmp = tmp_path
    folder = tmp / "reproduction"
    shutil.copytree(COMMITTED, folder)
    app = create_app(
        app_cfg(
            world=str(write_world(tmp)), db=tmp / "r.db", models_dir=tmp / "m", reference_dir=folder
        )
    )
    with TestClient(app) as client:
        yield client, folder


def test_the_api_serves_the_reference_and_its_figures(
    reference_app: tuple[TestClient, Path],
) -> None:
    client, folder = reference_app
    r = client.get("/api/evaluations/reference")
    assert r.status_code == 200, r.text
    assert r.json() == load_reference(folder)
    for f in r.json()["figures"]:
        png = client.get(f["url"])
        assert png.status_code == 200 and png.headers["content-type"] == "image/png"
        assert png.content == (folder / "figures" / f"{f['id']}.png").read_bytes()
    missing = client.get("/api/evaluations/reference/figures/nope.png")
    assert missing.status_code == 404 and "no figure 'nope'" in missing.text
    sneaky = client.get("/api/evaluations/reference/figures/..%2Fresults.png")
    assert sneaky.status_code == 404
    # The reference stays apart from this install's own evaluations.
    assert client.get("/api/evaluations").json() == []


def test_the_api_names_a_broken_reference_and_answers_null_without_one(
    reference_app: tuple[TestClient, Path],
) -> None:
    client, folder = reference_app
    good = (folder / "results.json").read_text()
    (folder / "results.json").write_text(good[: len(good) // 2])
    r = client.get("/api/evaluations/reference")
    assert r.status_code == 500 and "is not a reproduction's results" in r.text
    (folder / "results.json").unlink()
    r = client.get("/api/evaluations/reference")
    assert r.status_code == 200 and r.json() is None
    assert client.get("/api/evaluations/reference/figures/rdl.png").status_code == 404
    assert client.get("/api/health").status_code == 200, "the app goes on serving"


def test_an_app_without_a_reference_answers_null(tmp_path: Path) -> None:
    world = str(write_world(tmp_path))
    app = create_app(app_cfg(world=world, db=tmp_path / "n.db", models_dir=tmp_path / "m"))
    with TestClient(app) as client:
        r = client.get("/api/evaluations/reference")
        figure = client.get("/api/evaluations/reference/figures/rdl.png")
    assert r.status_code == 200 and r.json() is None
    assert figure.status_code == 404 and "no reference" in figure.text
