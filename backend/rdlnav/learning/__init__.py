"""Learning: datasets from the recorder, the paper's networks, training, the model registry.

Names load on first use, so that `rdlnav.learning.kinds` and `rdlnav.learning.drivers` can be
imported (by the CLI's parser, say) without importing torch.
"""

from __future__ import annotations

from rdlnav._lazy import lazy_exports

_EXPORTS = {
    "LearnedController": "controller",
    "load_controller": "controller",
    "DatasetError": "dataset",
    "EpisodeData": "dataset",
    "EpisodeSelector": "dataset",
    "SelectorError": "dataset",
    "effective_labels": "dataset",
    "load_episodes": "dataset",
    "parse_selector": "dataset",
    "split_episodes": "dataset",
    "DRIVER_NAMES": "drivers",
    "DriverError": "drivers",
    "make_controller": "drivers",
    "parse_driver": "drivers",
    "CONTROLLER_KINDS": "kinds",
    "KINDS": "kinds",
    "ControllerKind": "kinds",
    "KindSpec": "kinds",
    "MLPLSTM": "nets",
    "Autoencoder": "nets",
    "AutoencoderCfg": "nets",
    "ElmanRDL": "nets",
    "Encoder": "nets",
    "MLPLSTMCfg": "nets",
    "RDLCfg": "nets",
    "ModelError": "registry",
    "ModelRecord": "registry",
    "list_models": "registry",
    "load_record": "registry",
    "Cancelled": "progress",
    "TrainCfg": "config",
    "train": "training",
    "train_autoencoder": "autoencoder_training",
}
__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
