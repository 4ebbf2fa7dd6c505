"""The model registry: safetensors plus JSON, and a refusal for a different feature layout."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from rdlnav.learning import ModelError, list_models, load_controller, load_record
from rdlnav.learning.registry import current_layout, save_model


def _fake_sdl(models_dir: Path, layout: dict) -> str:
    tensors = {"head.weight": torch.zeros(1, 24), "head.bias": torch.zeros(1)}
    tensors |= {
        f"encoder.net.{i}.weight": torch.zeros(b, a)
        for i, (a, b) in zip(
            range(0, 10, 2), [(96, 80), (80, 60), (60, 50), (50, 30), (30, 20)], strict=True
        )
    }
    tensors |= {
        f"encoder.net.{i}.bias": torch.zeros(b)
        for i, b in zip(range(0, 10, 2), [80, 60, 50, 30, 20], strict=True)
    }
    rec = save_model(
        models_dir,
        kind="sdl",
        tensors=tensors,
        config={
            "controller": "sdl",
            "n_inputs": 24,
            "scale_deg": 30.0,
            "autoencoder": {"widths": [96, 80, 60, 50, 30, 20]},
        },
        layout=layout,
        normalisation={"grid_mean": [0.0] * 96, "grid_std": [1.0] * 96},
        dataset={},
    )
    return rec.id


def test_saved_model_is_safetensors_and_json(tmp_path: Path) -> None:
    model_id = _fake_sdl(tmp_path, current_layout())
    folder = tmp_path / model_id
    assert sorted(p.name for p in folder.iterdir()) == ["model.json", "model.safetensors"]
    meta = json.loads((folder / "model.json").read_text())
    assert meta["layout"]["hash"] == current_layout()["hash"]
    assert len(meta["layout"]["names"]) == 100
    assert [r.id for r in list_models(tmp_path)] == [model_id]
    controller = load_controller(model_id, tmp_path)
    assert controller.name == f"model:{model_id}"


def test_model_with_another_feature_layout_is_refused(tmp_path: Path) -> None:
    layout = current_layout()
    other = {"hash": "0123456789abcdef", "names": layout["names"][:96] + ["a", "b", "c", "d"]}
    model_id = _fake_sdl(tmp_path, other)
    with pytest.raises(ModelError, match=r"feature layout 0123456789abcdef.*first difference: 96"):
        load_controller(model_id, tmp_path)


def test_unknown_model_names_what_exists(tmp_path: Path) -> None:
    _fake_sdl(tmp_path, current_layout())
    with pytest.raises(ModelError, match="no model 'nope'.*known: sdl-"):
        load_record("nope", tmp_path)
