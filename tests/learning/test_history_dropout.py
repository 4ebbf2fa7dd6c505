"""History dropout: RDL's command-history inputs blanked in a share of the training windows."""

from __future__ import annotations

import numpy as np
import torch

from rdlnav.learning.config import TrainCfg
from rdlnav.learning.inputs import N_GRID, InputPath, history_dropout
from rdlnav.learning.nets import ElmanRDL, Encoder, RDLCfg
from rdlnav.learning.progress import never, quiet
from rdlnav.learning.recurrent import InputDropout, fit
from rdlnav.perception import FEATURE_NAMES


def test_input_dropout_fills_whole_windows_of_the_columns_drawn() -> None:
    torch.manual_seed(0)
    x = torch.randn(400, 6, 4)
    out = InputDropout(columns=(1, 3), fill=(7.0, -7.0), p=0.25)(x)
    dropped = (out[:, :, 1] == 7.0).all(dim=1)
    assert bool(((out[:, :, 3] == -7.0).all(dim=1) == dropped).all()), "both columns together"
    assert 0.15 < float(dropped.float().mean()) < 0.35
    assert torch.equal(out[~dropped], x[~dropped])
    assert torch.equal(out[:, :, [0, 2]], x[:, :, [0, 2]])
    assert torch.equal(InputDropout(columns=(1,), fill=(0.0,), p=0.0)(x), x)


def _path(encoder: bool) -> InputPath:
    rng = np.random.default_rng(0)
    path = InputPath(
        grid_mean=np.zeros(N_GRID, np.float32),
        grid_std=np.ones(N_GRID, np.float32),
        encoder=Encoder((N_GRID, 20)) if encoder else None,
    )
    frames = rng.normal(size=(50, len(FEATURE_NAMES))).astype(np.float32)
    return path.standardised_on([frames])


def test_history_columns_are_blanked_to_the_standardised_value_of_no_history() -> None:
    for encoder, n in ((True, 24), (False, N_GRID + 4)):
        path = _path(encoder)
        drop = history_dropout(path, 0.5)
        assert drop is not None and drop.columns == (n - 2, n - 1) and drop.p == 0.5
        assert path.input_mean is not None and path.input_std is not None
        expected = -path.input_mean[n - 2 :] / path.input_std[n - 2 :]
        assert np.allclose(drop.fill, expected, atol=1e-6)
    assert history_dropout(_path(True), 0.0) is None


def test_a_net_cannot_copy_an_input_that_is_always_blanked() -> None:
    """The label is written in input 1; blanked in every window, the net cannot read it."""
    rng = np.random.default_rng(0)
    seqs = []
    for _ in range(8):
        y = rng.choice([-20.0, 0.0, 30.0], size=16).astype(np.float32)
        x = np.stack([rng.normal(size=16), y / 30], axis=1).astype(np.float32)
        seqs.append((x, y))
    losses = {}
    for p in (0.0, 1.0):
        torch.manual_seed(0)
        net = ElmanRDL(2, 8)
        schedule = RDLCfg(epochs=60, window=16, lr=5e-2, weight_decay=0.0)
        drop = InputDropout(columns=(1,), fill=(0.0,), p=p)
        fit(
            net,
            seqs,
            schedule=schedule,
            validate=None,
            progress=quiet,
            should_stop=never,
            dropout=drop,
        )
        with torch.no_grad():
            out, _ = net(torch.from_numpy(seqs[0][0])[None], net.initial_state(1))
        losses[p] = float(np.mean((out[0].numpy() * 30 - seqs[0][1]) ** 2))
    assert losses[0.0] < 0.3 * losses[1.0]


def test_the_dropout_share_is_saved_with_the_model_config() -> None:
    cfg = TrainCfg.from_saved({"rdl": {"history_dropout": 0.5}})
    assert cfg.rdl.history_dropout == 0.5
