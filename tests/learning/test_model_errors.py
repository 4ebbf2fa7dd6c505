"""Damaged or hostile model files: one ModelError that names the file and what is wrong, never a
traceback from JSON, safetensors or PyTorch; the grid previews pass over such an autoencoder."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from safetensors.torch import load_file, save_file

from rdlnav.learning import ModelError, TrainCfg, load_controller
from rdlnav.learning import registry as registry_module
from rdlnav.learning.heads import build_head
from rdlnav.learning.inputs import N_EXPERT, N_GRID
from rdlnav.learning.kinds import KINDS
from rdlnav.learning.nets import Autoencoder, Encoder
from rdlnav.learning.previews import latest_autoencoder
from rdlnav.learning.registry import ModelRecord, current_layout, save_model


def _controller(models_dir: Path, kind: str = "rdl") -> ModelRecord:
    """A model of `kind` with freshly initialised weights, saved as training saves one."""
    spec, cfg = KINDS[kind], TrainCfg()
    widths = cfg.autoencoder.widths
    n_inputs = (widths[-1] if spec.uses_encoder else N_GRID) + N_EXPERT * spec.uses_expert_features
    head = build_head(spec, n_inputs, cfg)
    tensors = {f"head.{k}": v for k, v in head.net.state_dict().items()}
    normalisation = {"grid_mean": [0.1] * N_GRID, "grid_std": [1.5] * N_GRID}
    if head.standardize_inputs:
        normalisation |= {"input_mean": [0.2] * n_inputs, "input_std": [0.9] * n_inputs}
    config = head.config | {"controller": kind, "output_mode": "continuous", "n_inputs": n_inputs}
    if spec.uses_encoder:
        encoder = Encoder(widths).state_dict()
        tensors |= {f"encoder.{k}": v for k, v in encoder.items()}
        config["autoencoder"] = {"widths": list(widths)}
    return save_model(
        models_dir,
        kind=kind,
        tensors=tensors,
        config=config,
        layout=current_layout(),
        normalisation=normalisation,
        dataset={},
    )


def _autoencoder(models_dir: Path, created_at: str) -> ModelRecord:
    cfg = TrainCfg().autoencoder
    net = Autoencoder(cfg)
    return save_model(
        models_dir,
        kind="autoencoder",
        tensors={f"{k}": v for k, v in net.state_dict().items()},
        config={"autoencoder": asdict(cfg)},
        layout=current_layout(),
        normalisation={"grid_mean": [0.0] * N_GRID, "grid_std": [1.0] * N_GRID},
        dataset={},
        created_at=created_at,
    )


@pytest.mark.parametrize("kind", list(KINDS))
def test_a_sound_model_of_every_kind_loads_and_drives(tmp_path: Path, kind: str) -> None:
    rec = _controller(tmp_path, kind)
    ctl = load_controller(rec.id, tmp_path)
    out = ctl.raw_output(np.linspace(0, 1, N_GRID + N_EXPERT, dtype=np.float32))
    assert np.isfinite(out)


Edit = Callable[[Path], Any]


def _json(change: Callable[[dict[str, Any]], Any]) -> Edit:
    def edit(folder: Path) -> None:
        data = json.loads((folder / "model.json").read_text())
        change(data)
        (folder / "model.json").write_text(json.dumps(data))

    return edit


def _text(text: str | bytes) -> Edit:
    def edit(folder: Path) -> None:
        path = folder / "model.json"
        path.write_bytes(text if isinstance(text, bytes) else text.encode())

    return edit


def _tensors(change: Callable[[dict[str, torch.Tensor]], Any]) -> Edit:
    def edit(folder: Path) -> None:
        path = str(folder / "model.safetensors")
        tensors = load_file(path)
        change(tensors)
        save_file(tensors, path)

    return edit


def _weights_bytes(cut: Callable[[bytes], bytes]) -> Edit:
    def edit(folder: Path) -> None:
        path = folder / "model.safetensors"
        path.write_bytes(cut(path.read_bytes()))

    return edit


_NOT_SAFETENSORS = r"model\.safetensors is not a safetensors file: "

# Each damage, and what the message must say after the model's folder or id.
DAMAGE: dict[str, tuple[Edit, str]] = {
    "truncated weights": (_weights_bytes(lambda b: b[: len(b) // 2]), _NOT_SAFETENSORS),
    "weights cut in the header": (_weights_bytes(lambda b: b[:100]), _NOT_SAFETENSORS),
    "empty weights": (_weights_bytes(lambda b: b""), _NOT_SAFETENSORS),
    "text for weights": (_weights_bytes(lambda b: b"hello " * 20), _NOT_SAFETENSORS),
    "a tensor of the wrong shape": (
        _tensors(lambda t: t.update({"head.w_v.weight": torch.zeros(24, 100)})),
        r": tensor head\.w_v\.weight has shape \(24, 100\), the network expects \(24, 24\)",
    ),
    "a missing tensor": (
        _tensors(lambda t: t.pop("head.out.bias")),
        r": tensor head\.out\.bias is missing",
    ),
    "an encoder tensor missing": (
        _tensors(lambda t: t.pop("encoder.net.8.weight")),
        r": tensor encoder\.net\.8\.weight is missing",
    ),
    "a tensor the network lacks": (
        _tensors(lambda t: t.update({"head.extra": torch.zeros(3)})),
        r": tensor head\.extra is no part of the network",
    ),
    "integer weights": (
        _tensors(lambda t: t.update({"head.out.bias": torch.zeros(1, dtype=torch.int64)})),
        r": tensor head\.out\.bias is torch\.int64, not floating point",
    ),
    "NaN weights": (
        _tensors(lambda t: t["head.w_rec.weight"].fill_(float("nan"))),
        r": tensor head\.w_rec\.weight holds NaN or infinity",
    ),
    "no config": (_json(lambda d: d.pop("config")), r"model\.json: missing key 'config'"),
    "no normalisation": (
        _json(lambda d: d.pop("normalisation")),
        r"model\.json: missing key 'normalisation'",
    ),
    "no n_inputs": (
        _json(lambda d: d["config"].pop("n_inputs")),
        r"model\.json: missing key 'n_inputs' in 'config'",
    ),
    "no grid_std": (
        _json(lambda d: d["normalisation"].pop("grid_std")),
        r"model\.json: missing key 'grid_std' in 'normalisation'",
    ),
    "config a list": (_json(lambda d: d.update(config=[1])), r"'config' is a list, not a dict"),
    "kind a number": (_json(lambda d: d.update(kind=5)), r"'kind' is an int, not a str"),
    "layout a string": (_json(lambda d: d.update(layout="x")), r"'layout' is a str, not a dict"),
    "n_inputs a string": (
        _json(lambda d: d["config"].update(n_inputs="24")),
        r"'config\.n_inputs' is a str, not an int",
    ),
    "n_inputs off": (
        _json(lambda d: d["config"].update(n_inputs=25)),
        r"(tensor head\.w_v\.weight has shape|'config\.n_inputs' is 25)",
    ),
    "a short grid mean": (
        _json(lambda d: d["normalisation"].update(grid_mean=[0.0] * 3)),
        r"'normalisation\.grid_mean' must be 96 numbers, got 3 values",
    ),
    "a grid std of strings": (
        _json(lambda d: d["normalisation"].update(grid_std=["1"] * 96)),
        r"'normalisation\.grid_std' must be 96 numbers, got 96 values, one of them a str",
    ),
    "a short input mean": (
        _json(lambda d: d["normalisation"].update(input_mean=[0.0] * 5)),
        r"'normalisation\.input_mean' must be 24 numbers, got 5 values",
    ),
    "encoder widths that skip the grid": (
        _json(lambda d: d["config"]["autoencoder"].update(widths=[50, 30, 20])),
        r"'config\.autoencoder\.widths' is \[50, 30, 20\]; an encoder's widths are positive "
        r"and the first is 96",
    ),
    "encoder widths that differ from the weights": (
        _json(lambda d: d["config"]["autoencoder"].update(widths=[96, 5])),
        r"tensor encoder\.net\.0\.weight has shape \(80, 96\), the network expects \(5, 96\)",
    ),
    "a huge Elman layer": (
        _json(lambda d: d["config"]["rdl"].update(hidden=10**9)),
        r"tensor head\.w_v\.weight has shape \(24, 24\), the network expects \(1000000000, 24\)",
    ),
    "a negative Elman layer": (
        _json(lambda d: d["config"]["rdl"].update(hidden=-3)),
        r": its config builds no network: ",
    ),
    "an unknown output mode": (
        _json(lambda d: d["config"].update(output_mode="wiggle")),
        r"'config\.output_mode' is 'wiggle', not one of snap, continuous",
    ),
    "an unknown key": (_json(lambda d: d.update(extra=1)), r"model\.json: unknown key 'extra'"),
    "a JSON list": (_text("[1, 2]"), r"model\.json: a list, not a JSON object"),
    "JSON null": (_text("null"), r"model\.json: null, not a JSON object"),
    "not JSON": (_text("{'id': 1}"), r"model\.json: not valid JSON: "),
    "not UTF-8": (_text(b"\xff\xfe{}"), r"model\.json: cannot read: 'utf-8' codec"),
    "JSON nested past the parser": (
        _text("[" * 100_000 + "]" * 100_000),
        r"model\.json: arrays or objects nested more than 16 deep",
    ),
    "JSON nested within the parser": (
        _json(lambda d: d["metrics"].update(x=json.loads("[" * 500 + "]" * 500))),
        r"model\.json: arrays or objects nested more than 16 deep",
    ),
    "a NaN": (
        _json(lambda d: d["normalisation"].update(grid_std=[float("nan")] * 96)),
        r"model\.json: a number is nan; a model keeps finite numbers only",
    ),
    "an overflowing number": (
        _text('{"id": "x", "metrics": {"mse": 1e999}}'),
        r"model\.json: a number is inf; a model keeps finite numbers only",
    ),
    "a number of 5000 digits": (
        _text('{"id": ' + "9" * 5000 + "}"),
        r"model\.json: not valid JSON: ",
    ),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_model_is_one_model_error_naming_it(tmp_path: Path, damage: str) -> None:
    edit, says = DAMAGE[damage]
    rec = _controller(tmp_path)
    edit(Path(rec.path))
    with pytest.raises(ModelError) as caught:
        load_controller(rec.id, tmp_path)
    message = str(caught.value)
    assert rec.path in message or f"model {rec.id}:" in message, message
    assert caught.match(says)
    assert "Traceback" not in message and "\n" not in message


def test_a_huge_model_json_is_refused_unread(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    rec = _controller(tmp_path)
    size = (Path(rec.path) / "model.json").stat().st_size
    monkeypatch.setattr(registry_module, "MAX_JSON_BYTES", size - 1)
    monkeypatch.setattr(Path, "read_text", lambda *_a, **_k: pytest.fail("read"))
    with pytest.raises(ModelError, match=rf"model\.json: {size} bytes; a model\.json is at most"):
        load_controller(rec.id, tmp_path)


def test_huge_weights_are_refused_unread(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    rec = _controller(tmp_path)
    monkeypatch.setattr(registry_module, "MAX_WEIGHTS_BYTES", 1000)
    monkeypatch.setattr(registry_module, "load_file", lambda *_a: pytest.fail("read"))
    with pytest.raises(ModelError, match=r"model\.safetensors: \d+ bytes; weights are at most"):
        load_controller(rec.id, tmp_path)


def test_grid_previews_pass_over_a_damaged_newest_autoencoder(tmp_path: Path) -> None:
    older = _autoencoder(tmp_path, "2026-01-01T00:00:00+00:00")
    newest = _autoencoder(tmp_path, "2026-06-01T00:00:00+00:00")
    (Path(newest.path) / "model.safetensors").write_bytes(b"\x00" * 40)
    preview = latest_autoencoder(tmp_path)
    assert preview is not None and preview.record.id == older.id
    grid = np.linspace(0, 1, N_GRID, dtype=np.float32)
    assert preview.reconstruct(grid).shape == (N_GRID,)
    assert latest_autoencoder(tmp_path) is preview  # the damaged one is not read again


@pytest.mark.parametrize(
    "damage",
    ["truncated weights", "a short grid mean", "no config", "encoder widths that skip the grid"],
)
def test_grid_previews_without_a_sound_autoencoder_have_none(tmp_path: Path, damage: str) -> None:
    rec = _autoencoder(tmp_path, "2026-01-01T00:00:00+00:00")
    edit = DAMAGE[damage][0]
    edit(Path(rec.path))
    assert latest_autoencoder(tmp_path) is None


def test_grid_previews_refuse_autoencoder_weights_of_another_shape(tmp_path: Path) -> None:
    rec = _autoencoder(tmp_path, "2026-01-01T00:00:00+00:00")
    _tensors(lambda t: t.update({"decoder.0.weight": torch.zeros(3, 3)}))(Path(rec.path))
    assert latest_autoencoder(tmp_path) is None
