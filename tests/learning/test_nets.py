"""The paper's networks: widths, activations, least squares, and a recurrence that remembers."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import nn

from rdlnav.learning import (
    MLPLSTM,
    Autoencoder,
    AutoencoderCfg,
    ElmanRDL,
    Encoder,
    MLPLSTMCfg,
    RDLCfg,
)
from rdlnav.learning.config import TrainCfg
from rdlnav.learning.heads import Head, LinearHead, build_head
from rdlnav.learning.kinds import KINDS
from rdlnav.learning.nets import SCALE


def test_autoencoder_widths_and_activations() -> None:
    ae = Autoencoder(AutoencoderCfg())
    linears = [m for m in ae.modules() if isinstance(m, nn.Linear)]
    widths = [linears[0].in_features] + [m.out_features for m in linears]
    assert widths == [96, 80, 60, 50, 30, 20, 30, 50, 60, 80, 96]
    acts = [type(m) for m in ae.encoder.net if not isinstance(m, nn.Linear)]
    assert acts == [nn.Tanh, nn.Tanh, nn.Tanh, nn.Tanh, nn.Sigmoid]
    h = ae.encoder(torch.randn(64, 96) * 10)
    assert h.shape == (64, 20) and bool((h > 0).all()), "middle-layer features are positive"


def test_encoder_is_its_own_module_and_freezes_in_one_line() -> None:
    enc = Encoder((96, 80, 60, 50, 30, 20))
    enc.requires_grad_(False)
    assert not any(p.requires_grad for p in enc.parameters())


def test_rdl_is_an_elman_layer_of_24_logistic_units() -> None:
    net = ElmanRDL(24, RDLCfg().hidden)
    assert net.w_rec.weight.shape == (24, 24) and net.w_v.weight.shape == (24, 24)
    _, s = net.step(torch.randn(3, 24), net.initial_state(3))
    assert s.shape == (3, 24) and bool(((s > 0) & (s < 1)).all())
    v, s0 = torch.randn(1, 24), torch.rand(1, 24)
    y, s1 = net.step(v, s0)
    expected = torch.sigmoid(s0 @ net.w_rec.weight.T + v @ net.w_v.weight.T + net.w_v.bias)
    assert torch.allclose(s1, expected) and torch.allclose(y, net.out(expected).squeeze(-1))


def test_rdl_sequence_forward_is_its_step_run_frame_by_frame() -> None:
    """Training runs whole windows through torch's tanh RNN; driving and the definition run
    `step`. Outputs, carried state and gradients must be the same function."""
    torch.manual_seed(0)
    net = ElmanRDL(24, RDLCfg().hidden)
    v, s0 = torch.randn(5, 30, 24), torch.rand(5, 24)
    y, s = net(v, s0)
    ys, state = [], s0
    for t in range(v.shape[1]):
        y_t, state = net.step(v[:, t], state)
        ys.append(y_t)
    y_ref = torch.stack(ys, dim=1)
    assert y.shape == (5, 30) and s.shape == (5, 24)
    assert torch.allclose(y, y_ref, atol=1e-6) and torch.allclose(s, state, atol=1e-6)
    grads = []
    for out in (y, y_ref):
        net.zero_grad()
        (out**2).sum().backward(retain_graph=True)
        grads.append([p.grad.clone() for p in net.parameters()])
    for fast, ref in zip(*grads, strict=True):
        assert torch.allclose(fast, ref, rtol=1e-4, atol=1e-5)


def test_sdl_weights_equal_numpy_least_squares() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(500, 24)).astype(np.float32)
    y = (x @ rng.normal(size=24) * 10 + rng.normal(size=500)).astype(np.float32)
    head = _fit_sdl([(x[:300], y[:300]), (x[300:], y[300:])])
    a = np.concatenate([x, np.ones((500, 1))], axis=1)
    w, *_ = np.linalg.lstsq(a, y / SCALE, rcond=None)
    assert np.allclose(head.net.weight.detach().numpy()[0], w[:-1], atol=1e-5)
    assert head.net.bias.item() == pytest.approx(w[-1], abs=1e-5)


def _memory_task(n: int, length: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """A cue appears once; the label is +30 for the next 6 steps, then 0: a pit out of view."""
    rng = np.random.default_rng(seed)
    seqs = []
    for _ in range(n):
        x = np.zeros((length, 24), np.float32)
        y = np.zeros(length, np.float32)
        for t in rng.choice(np.arange(2, length - 8), size=3, replace=False):
            x[t, 0] = 1.0
            y[t : t + 6] = 30.0
        seqs.append((x, y))
    return seqs


def _fit_quietly(head: Head, train: list) -> Head:
    head.fit(train, [], progress=lambda e: None, should_stop=lambda: False)
    return head


def _fit_sdl(train: list) -> Head:
    return _fit_quietly(LinearHead(24), train)


def _recurrent(kind: str, *, epochs: int, lr: float) -> Head:
    """The kind's head over 24 inputs, on a schedule for the memory task."""
    schedule = {"epochs": epochs, "window": 60, "lr": lr, "weight_decay": 0.0, "clip_grad": 1.0}
    cfg = TrainCfg(rdl=RDLCfg(**schedule), mlp_lstm=MLPLSTMCfg(**schedule))
    return build_head(KINDS[kind], 24, cfg)


def test_rdl_learns_what_a_memoryless_model_cannot() -> None:
    torch.manual_seed(0)
    train, test = _memory_task(24, 60, 0), _memory_task(8, 60, 1)
    head = _recurrent("rdl", epochs=300, lr=0.02)
    assert isinstance(head.net, ElmanRDL) and head.net.hidden == 24
    rdl = _fit_quietly(head, train).evaluate(test)
    sdl = _fit_sdl(train).evaluate(test)
    assert rdl["command_accuracy"] > 0.95
    assert sdl["command_accuracy"] < 0.9 and rdl["mse"] < 0.3 * sdl["mse"]


def test_mlp_lstm_classifies_the_commands_as_the_paper_does() -> None:
    """One output unit per command, cross-entropy; the most likely command drives."""
    torch.manual_seed(0)
    train, test = _memory_task(24, 60, 0), _memory_task(8, 60, 1)
    head = _recurrent("mlp-lstm", epochs=150, lr=0.01)
    assert isinstance(head.net, MLPLSTM) and head.net.out.out_features == 3
    _fit_quietly(head, train)
    preds = head.predict(test[0][0])
    assert set(np.unique(preds)) <= {-20.0, 0.0, 30.0}, "outputs are commands, not averages"
    result = head.evaluate(test)
    assert result["command_accuracy"] > 0.95 and result["loss"] < 0.2


def test_the_mlp_ablation_has_no_memory() -> None:
    """The MLP-LSTM with its LSTM swapped for a feedforward layer: each output depends on its
    own frame only, so the memory task (act on a cue for 6 steps after it left the view) is
    beyond it, where the MLP-LSTM with the same training solves it."""
    torch.manual_seed(0)
    train, test = _memory_task(24, 60, 0), _memory_task(8, 60, 1)
    head = _recurrent("mlp", epochs=150, lr=0.01)
    net = head.net
    assert isinstance(net, MLPLSTM)
    assert not any(isinstance(m, torch.nn.LSTM) for m in net.modules())
    _fit_quietly(head, train)
    x = torch.from_numpy(test[0][0])[None]
    changed_past = x.clone()
    changed_past[0, :30] = torch.rand(30, 24)
    state = net.initial_state(1)
    with torch.no_grad():
        now, _ = net(x, state)
        other, _ = net(changed_past, state)
    assert torch.equal(now[0, 30:], other[0, 30:]), "the past changes nothing"
    # It can only learn the cue's own step (1 in 6 of the +30 labels).
    assert head.evaluate(test)["command_accuracy"] < 0.9
