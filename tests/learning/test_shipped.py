"""The models that come with the project: each loads against today's perception, carries its
card, drives the Test world, and serve's install copies them without touching a user's own."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from rdlnav.control import rollout
from rdlnav.learning import list_models, load_controller
from rdlnav.learning.kinds import PAPER_KINDS
from rdlnav.learning.shipped import install_shipped
from rdlnav.settings import get_settings
from rdlnav.sim import Simulation
from rdlnav.world import load_world

SHIPPED = get_settings().shipped_models_dir


def _controllers() -> list:
    return [r for r in list_models(SHIPPED) if r.kind in PAPER_KINDS]


def test_each_of_the_papers_controllers_is_shipped_with_a_card() -> None:
    records = list_models(SHIPPED)
    assert all(r.shipped for r in records), [r.id for r in records if not r.shipped]
    assert sorted(r.kind for r in _controllers()) == sorted(PAPER_KINDS)
    for r in _controllers():
        assert r.card.startswith("# ") and "Test world" in r.card, r.id
        if r.autoencoder_id:  # the autoencoder it was trained on comes with it
            assert (SHIPPED / r.autoencoder_id / "model.json").is_file(), r.id


@pytest.mark.slow
@pytest.mark.parametrize("kind", PAPER_KINDS)
def test_a_shipped_controller_drives_the_test_world(kind: str) -> None:
    record = next(r for r in _controllers() if r.kind == kind)
    record.check_layout()
    controller = load_controller(record.id, SHIPPED, allow_paths=False)
    sim = Simulation(load_world("test"))
    try:
        result = rollout(sim, controller, steps=40)
    finally:
        sim.close()
    assert result.steps == 40
    assert result.distance_m > 5.0, f"{kind} barely moved: {result.distance_m:.1f} m"


def test_install_copies_once_and_keeps_a_users_own(tmp_path: Path) -> None:
    models = tmp_path / "models"
    copied = install_shipped(models, SHIPPED)
    assert sorted(copied) == sorted(r.id for r in list_models(SHIPPED))
    assert install_shipped(models, SHIPPED) == []
    mine = models / copied[0] / "model.json"
    mine.write_text(mine.read_text().replace('"shipped": true', '"shipped": true '))
    shutil.rmtree(models / copied[1])
    assert install_shipped(models, SHIPPED) == [copied[1]]
    assert mine.read_text().endswith("}") and '"shipped": true ' in mine.read_text()


def test_install_unmarks_the_models_an_older_version_shipped(tmp_path: Path) -> None:
    models, older = tmp_path / "models", tmp_path / "older"
    current = list_models(SHIPPED)
    shutil.copytree(current[0].path, older / "rdl-20200101-000000-abcdef")
    old = older / "rdl-20200101-000000-abcdef" / "model.json"
    old.write_text(old.read_text().replace(current[0].id, "rdl-20200101-000000-abcdef"))
    assert install_shipped(models, older) == ["rdl-20200101-000000-abcdef"]
    install_shipped(models, SHIPPED)  # the next version: the older model is no longer shipped
    marked = {r.id: r.shipped for r in list_models(models)}
    assert marked == {r.id: True for r in current} | {"rdl-20200101-000000-abcdef": False}
    kept = next(r for r in list_models(models) if r.id == "rdl-20200101-000000-abcdef")
    assert kept.card == current[0].card, "its card stays"
