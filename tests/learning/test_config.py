"""TrainCfg: one run's configuration from a job's flat parameters, and back from a saved model."""

from __future__ import annotations

from dataclasses import asdict, replace

from rdlnav.learning import TrainCfg
from rdlnav.learning.nets import AutoencoderCfg, MLPLSTMCfg, RDLCfg


def test_no_parameters_is_the_default_run() -> None:
    assert TrainCfg.from_params({}) == TrainCfg()


def test_every_flat_parameter_sets_its_field() -> None:
    cfg = TrainCfg.from_params(
        {
            "controller": "mlp-lstm",
            "episodes": "tag=demo",
            "autoencoder_episodes": "world=train",
            "autoencoder_id": "autoencoder-1",
            "seed": "3",
            "output_mode": "snap",
        }
    )
    assert cfg == TrainCfg(
        controller="mlp-lstm",
        episodes="tag=demo",
        autoencoder_episodes="world=train",
        autoencoder_id="autoencoder-1",
        seed=3,
        output_mode="snap",
    )


def test_epochs_set_both_recurrent_nets_and_autoencoder_epochs_the_autoencoder() -> None:
    cfg = TrainCfg.from_params({"epochs": 7, "autoencoder_epochs": "2"})
    default = TrainCfg()
    assert cfg.rdl == replace(default.rdl, epochs=7)
    assert cfg.mlp_lstm == replace(default.mlp_lstm, epochs=7)
    assert cfg.autoencoder == replace(default.autoencoder, epochs=2)


def test_missing_none_and_zero_epochs_keep_the_defaults() -> None:
    params = {
        "controller": None,
        "episodes": None,
        "seed": None,
        "output_mode": None,
        "epochs": 0,
        "autoencoder_epochs": None,
    }
    assert TrainCfg.from_params(params) == TrainCfg()
    assert TrainCfg.from_params({"seed": 0}).seed == 0


def test_a_saved_config_gives_back_the_nets_configs() -> None:
    cfg = TrainCfg(
        autoencoder=AutoencoderCfg(widths=(96, 40, 10), epochs=3),
        rdl=RDLCfg(hidden=12, standardize_inputs=False),
        mlp_lstm=MLPLSTMCfg(mlp=(16,), lstm=8, memory=False, output="regression"),
    )
    saved = {
        "controller": "rdl",
        "n_inputs": 14,
        "autoencoder": asdict(cfg.autoencoder) | {"widths": [96, 40, 10]},  # JSON has lists
        "rdl": asdict(cfg.rdl) | {"other": 1},  # a key that names no field is ignored
        "mlp_lstm": asdict(cfg.mlp_lstm) | {"mlp": [16]},
    }
    back = TrainCfg.from_saved(saved)
    assert (back.autoencoder, back.rdl, back.mlp_lstm) == (cfg.autoencoder, cfg.rdl, cfg.mlp_lstm)


def test_an_mlp_lstm_saved_before_it_could_classify_regresses() -> None:
    back = TrainCfg.from_saved({"mlp_lstm": {"mlp": [64, 32], "lstm": 32}})
    assert back.mlp_lstm == MLPLSTMCfg(output="regression")
    assert TrainCfg.from_saved({}) == TrainCfg()
