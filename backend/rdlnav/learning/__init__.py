"""Learning: datasets from the recorder, the paper's networks, training, the model registry."""

from rdlnav.learning.controller import LearnedController, load_controller
from rdlnav.learning.dataset import (
    DatasetError,
    EpisodeData,
    EpisodeSelector,
    SelectorError,
    effective_labels,
    load_episodes,
    parse_selector,
    split_episodes,
)
from rdlnav.learning.nets import (
    MLPLSTM,
    Autoencoder,
    AutoencoderCfg,
    ElmanRDL,
    Encoder,
    MLPLSTMCfg,
    RDLCfg,
)
from rdlnav.learning.registry import ModelError, ModelRecord, list_models, load_record
from rdlnav.learning.train import Cancelled, TrainCfg, train, train_autoencoder

__all__ = [
    "MLPLSTM",
    "Autoencoder",
    "AutoencoderCfg",
    "Cancelled",
    "DatasetError",
    "ElmanRDL",
    "Encoder",
    "EpisodeData",
    "EpisodeSelector",
    "LearnedController",
    "MLPLSTMCfg",
    "ModelError",
    "ModelRecord",
    "RDLCfg",
    "SelectorError",
    "TrainCfg",
    "effective_labels",
    "list_models",
    "load_controller",
    "load_episodes",
    "load_record",
    "parse_selector",
    "split_episodes",
    "train",
    "train_autoencoder",
]
