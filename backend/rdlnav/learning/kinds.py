"""The kinds of learned controller: one table that training, driving, the report, the CLI and
the training page all read. Importing it loads no torch."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

__all__ = [
    "ABLATIONS",
    "CONTROLLER_KINDS",
    "ENCODERLESS",
    "END_TO_END",
    "KINDS",
    "LINEAR",
    "MEMORYLESS",
    "METHOD",
    "PAPER_KINDS",
    "ControllerKind",
    "KindSpec",
    "Net",
    "kind_spec",
]

ControllerKind = Literal["sdl", "rdl", "mlp-lstm", "mlp", "rdl-grid"]
Net = Literal["linear", "elman", "mlp_lstm"]


@dataclass(frozen=True, kw_only=True)
class KindSpec:
    """What one controller kind is made of and how it is shown."""

    name: ControllerKind
    label: str  # the short name in tables and figures
    help: str  # one line for the CLI and the training page
    net: Net  # the network after the inputs: least squares, the Elman layer, or MLP-LSTM
    uses_encoder: bool  # the frozen autoencoder's 20 features replace the 96 grid values
    uses_expert_features: bool  # the 4 expert features join the grid's (or encoder's)
    memory: bool  # the network keeps state from one step to the next
    paper: bool  # one of the paper's three controllers (Table I); else our ablation


KINDS: dict[str, KindSpec] = {
    s.name: s
    for s in (
        KindSpec(
            name="sdl",
            label="Basic SDL",
            help="autoencoder + least squares (the paper's baseline 1)",
            net="linear",
            uses_encoder=True,
            uses_expert_features=True,
            memory=False,
            paper=True,
        ),
        KindSpec(
            name="rdl",
            label="RDL",
            help="autoencoder + Elman RNN (the paper's method)",
            net="elman",
            uses_encoder=True,
            uses_expert_features=True,
            memory=True,
            paper=True,
        ),
        KindSpec(
            name="mlp-lstm",
            label="MLP-LSTM",
            help="the 96 grid values end to end (the paper's baseline 2)",
            net="mlp_lstm",
            uses_encoder=False,
            uses_expert_features=False,
            memory=True,
            paper=True,
        ),
        KindSpec(
            name="mlp",
            label="MLP (no memory)",
            help="ablation: the MLP-LSTM without its LSTM",
            net="mlp_lstm",
            uses_encoder=False,
            uses_expert_features=False,
            memory=False,
            paper=False,
        ),
        KindSpec(
            name="rdl-grid",
            label="RDL without autoencoder",
            help="ablation: the 96 grid values and 4 expert features into RDL's Elman layer",
            net="elman",
            uses_encoder=False,
            uses_expert_features=True,
            memory=True,
            paper=False,
        ),
    )
}
CONTROLLER_KINDS: tuple[str, ...] = get_args(ControllerKind)
assert tuple(KINDS) == CONTROLLER_KINDS, "KINDS and ControllerKind list the same kinds"
# The kinds by the part they play in the paper's comparisons and in ours, for code that
# compares two of them (the claim checks, the report's findings).
METHOD: ControllerKind = "rdl"  # the paper's method
LINEAR: ControllerKind = "sdl"  # its memoryless linear baseline
END_TO_END: ControllerKind = "mlp-lstm"  # its end-to-end recurrent baseline
MEMORYLESS: ControllerKind = "mlp"  # END_TO_END without its memory
ENCODERLESS: ControllerKind = "rdl-grid"  # METHOD without its autoencoder
PAPER_KINDS: tuple[str, ...] = tuple(k for k, s in KINDS.items() if s.paper)
ABLATIONS: tuple[str, ...] = tuple(k for k, s in KINDS.items() if not s.paper)


def kind_spec(kind: str) -> KindSpec:
    """The spec of a controller kind; ValueError names the known kinds."""
    try:
        return KINDS[kind]
    except KeyError:
        raise ValueError(
            f"unknown controller kind {kind!r}: choose one of {', '.join(KINDS)}"
        ) from None
