"""Fixtures of the evaluation tests: a tiny world and a model trained in it."""

from __future__ import annotations

from pathlib import Path

import pytest

from rdlnav.data import make_engine
from rdlnav.learning import TrainCfg, train
from rdlnav.learning.nets import RDLCfg
from tests.conftest import DB_KINDS, new_database, record_demos, write_world


@pytest.fixture(scope="module", params=DB_KINDS)
def trained(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, Path, str]:
    """A tiny world and an RDL model trained (briefly) on demonstrations recorded in it, on
    each database engine."""
    tmp = tmp_path_factory.mktemp("eval")
    world, db = write_world(tmp), new_database(request, request.param, tmp)
    record_demos(db, world)
    cfg = TrainCfg(controller="rdl", episodes="tag=demo", rdl=RDLCfg(epochs=5))
    rec = train(cfg, engine=make_engine(db), models_dir=tmp / "models")
    return world, tmp / "models", rec.id
