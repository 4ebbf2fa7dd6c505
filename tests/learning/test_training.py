"""`train` end to end on a tiny world's recordings: the RDL ablation without the autoencoder."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rdlnav.data import make_engine
from rdlnav.learning import TrainCfg, load_controller, load_episodes, parse_selector, train
from rdlnav.learning.nets import RDLCfg
from rdlnav.learning.registry import list_models, load_tensors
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

    from rdlnav.learning.nets import ElmanRDL
    from rdlnav.learning.training import _inputs, _predict

    ep = load_episodes(engine, parse_selector("tag=demo"))[0]
    ctl = load_controller(rec.id, tmp_path / "models")
    driven = np.array([ctl.raw_output(f.astype(np.float32)) for f in ep.features])
    mean, std = (np.array(rec.normalisation[k], np.float32) for k in ("grid_mean", "grid_std"))
    x = _inputs(ep, "rdl-grid", None, mean, std)
    x = (x - np.array(rec.normalisation["input_mean"])) / np.array(rec.normalisation["input_std"])
    net = ElmanRDL(100, 24)
    net.load_state_dict({k[len("head.") :]: v for k, v in tensors.items()})
    assert driven == pytest.approx(_predict(net, x.astype(np.float32)), abs=1e-3)
    assert np.std(driven) > 0, "the output follows the frames"
