"""`train` end to end on a tiny world's recordings: every kind, and RDL without its autoencoder."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import Engine

from rdlnav.control import rollout
from rdlnav.data import make_engine
from rdlnav.learning import TrainCfg, load_controller, load_episodes, parse_selector, train
from rdlnav.learning.heads import build_head
from rdlnav.learning.inputs import InputPath, frozen_encoder
from rdlnav.learning.kinds import KINDS
from rdlnav.learning.nets import ElmanRDL, RDLCfg
from rdlnav.learning.registry import list_models, load_tensors
from rdlnav.sim import Simulation
from rdlnav.world import load_world
from tests.conftest import record_demos, write_world


def test_rdl_without_autoencoder_reads_the_grid_and_drives_as_it_trained(tmp_path: Path) -> None:
    """The same Elman layer as RDL, fed the 96 grid values and the 4 expert features: no
    autoencoder is trained or stored, and driving frame by frame gives the outputs that the
    offline pass over the episode gives."""
    db = tmp_path / "data.db"
    record_demos(db, write_world(tmp_path))
    engine = make_engine(db)
    cfg = TrainCfg(controller="rdl-grid", episodes="tag=demo", rdl=RDLCfg(epochs=5))
    rec = train(cfg, engine=engine, models_dir=tmp_path / "models")
    assert rec.kind == "rdl-grid" and rec.autoencoder_id is None
    assert rec.config["n_inputs"] == 100 and rec.config["rdl"]["hidden"] == 24
    assert list_models(tmp_path / "models", kind="autoencoder") == []
    tensors = load_tensors(rec)
    assert not any(k.startswith("encoder.") for k in tensors)
    assert tuple(tensors["head.w_v.weight"].shape) == (24, 100)

    ep = load_episodes(engine, parse_selector("tag=demo"))[0]
    ctl = load_controller(rec.id, tmp_path / "models")
    driven = np.array([ctl.raw_output(f.astype(np.float32)) for f in ep.features])
    norm = {k: np.array(v, np.float32) for k, v in rec.normalisation.items()}
    x = (ep.features[:, :96] - norm["grid_mean"]) / norm["grid_std"]
    x = np.concatenate([x, ep.features[:, 96:]], axis=1)
    x = (x - norm["input_mean"]) / norm["input_std"]
    head = build_head(KINDS["rdl-grid"], 100, cfg)
    assert isinstance(head.net, ElmanRDL)
    head.net.load_state_dict({k[len("head.") :]: v for k, v in tensors.items()})
    assert driven == pytest.approx(head.predict(x.astype(np.float32)), abs=1e-3)
    assert np.std(driven) > 0, "the output follows the frames"


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Engine]:
    """The tiny world and its recorded demos, shared by the tests of every kind."""
    folder = tmp_path_factory.mktemp("demos")
    world = write_world(folder)
    record_demos(folder / "data.db", world)
    return world, make_engine(folder / "data.db")


@pytest.mark.parametrize("kind", list(KINDS))
def test_every_kind_trains_saves_loads_and_drives(
    kind: str, demos: tuple[Path, Engine], tmp_path: Path
) -> None:
    """One epoch of each kind: its model.json holds the sections that rebuild it, it loads as a
    controller, drives the robot, and frame by frame gives what the offline pass gives."""
    world_path, engine = demos
    spec = KINDS[kind]
    params = {"controller": kind, "episodes": "tag=demo", "epochs": 1, "autoencoder_epochs": 1}
    rec = train(TrainCfg.from_params(params), engine=engine, models_dir=tmp_path)
    assert rec.kind == kind and (rec.autoencoder_id is not None) == spec.uses_encoder
    section = {"linear": set(), "elman": {"rdl"}, "mlp_lstm": {"mlp_lstm"}}[spec.net]
    common = {"controller", "output_mode", "seed", "scale_deg", "n_inputs"}
    assert set(rec.config) == common | section | ({"autoencoder"} if spec.uses_encoder else set())
    assert rec.config["n_inputs"] == (20 if spec.uses_encoder else 96) + (
        4 if spec.uses_expert_features else 0
    )
    standardised = {"input_mean", "input_std"} if spec.net == "elman" else set()
    assert set(rec.normalisation) == {"grid_mean", "grid_std"} | standardised
    tensors = load_tensors(rec)
    assert any(k.startswith("encoder.") for k in tensors) == spec.uses_encoder

    ctl = load_controller(rec.id, tmp_path)
    commands: list[float] = []
    sim = Simulation(load_world(world_path))
    try:
        rollout(sim, ctl, steps=2, on_step=lambda obs, command: commands.append(command))
    finally:
        sim.close()
    assert len(commands) == 2 and all(-20.0 <= c <= 30.0 for c in commands)

    ep = load_episodes(engine, parse_selector("tag=demo"))[0]
    ctl.reset()
    driven = np.array([ctl.raw_output(f) for f in ep.features])
    head = build_head(spec, rec.config["n_inputs"], TrainCfg.from_saved(rec.config))
    head.net.load_state_dict({k[5:]: v for k, v in tensors.items() if k.startswith("head.")})
    widths = tuple(rec.config.get("autoencoder", {}).get("widths", ()))
    encoder = frozen_encoder(widths, tensors) if spec.uses_encoder else None
    path = InputPath.from_normalisation(
        rec.normalisation, encoder=encoder, expert_features=spec.uses_expert_features
    )
    offline = head.predict(path(ep.features))
    # float32 rounding, relative to the outputs' range: least squares on a one-epoch encoder's
    # features gives large weights that cancel.
    assert driven == pytest.approx(offline, abs=1e-3 * max(1.0, float(np.abs(offline).max())))


def test_rdl_training_blanks_the_command_history_in_the_share_configured(
    demos: tuple[Path, Engine], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The Elman layer's fit gets the history dropout of its config, on the last two inputs."""
    from rdlnav.learning import recurrent

    seen: list[object] = []
    real_fit = recurrent.fit

    def spy(*args: object, **kwargs: object) -> None:
        seen.append(kwargs.get("dropout"))
        real_fit(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(recurrent, "fit", spy)
    _, engine = demos
    for share in (0.0, 0.5):
        base = TrainCfg.from_params({"episodes": "tag=demo", "epochs": 1, "autoencoder_epochs": 1})
        cfg = replace(base, rdl=replace(base.rdl, history_dropout=share))
        rec = train(cfg, engine=engine, models_dir=tmp_path)
        assert rec.config["rdl"]["history_dropout"] == share
    assert seen[0] is None
    drop = seen[1]
    assert isinstance(drop, recurrent.InputDropout) and drop.p == 0.5 and drop.columns == (22, 23)
