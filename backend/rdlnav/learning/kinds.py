"""The kinds of learned controller, and which parts of the pipeline each one uses."""

from __future__ import annotations

from typing import Literal, get_args

__all__ = ["CONTROLLER_KINDS", "ELMAN", "GRID_ONLY", "NO_ENCODER", "ControllerKind"]

ControllerKind = Literal["sdl", "rdl", "mlp-lstm", "mlp", "rdl-grid"]
CONTROLLER_KINDS: tuple[str, ...] = get_args(ControllerKind)
# The controllers that read the depth grid end to end, without the autoencoder or the expert
# features: the MLP-LSTM baseline and its memoryless ablation (the same net, no LSTM).
GRID_ONLY = ("mlp-lstm", "mlp")
# Every controller without the autoencoder: those two, and RDL's ablation "rdl-grid", the same
# Elman layer fed the 96 standardised grid values and the 4 expert features (100 inputs).
NO_ENCODER = (*GRID_ONLY, "rdl-grid")
# The controllers with the paper's Elman layer.
ELMAN = ("rdl", "rdl-grid")
