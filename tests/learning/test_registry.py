"""The model registry: safetensors plus JSON, a refusal for a different feature layout, a list
that leaves damaged folders out, and ids only where paths are not allowed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from rdlnav.learning import ModelError, list_models, load_controller, load_record
from rdlnav.learning.drivers import make_controller
from rdlnav.learning.registry import current_layout, save_model
from rdlnav.world import BuiltWorld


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


def test_a_broken_model_json_is_left_out_of_the_list(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """One damaged folder among the models: the list is the sound models, and a warning names
    each damaged folder once."""
    model_id = _fake_sdl(tmp_path, current_layout())
    sound = json.loads((tmp_path / model_id / "model.json").read_text())
    broken = {
        "deep": "[" * 100_000 + "]" * 100_000,
        "nested": json.dumps(sound | {"metrics": {"m": json.loads("[" * 900 + "]" * 900)}}),
        "list": "[]",
        "bad-date": json.dumps(sound | {"created_at": 5}),
        "half": '{"id": "half", "kind": "sdl"',
    }
    for name, text in broken.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "model.json").write_text(text)
    with caplog.at_level("WARNING", logger="rdlnav.learning.registry"):
        assert [r.id for r in list_models(tmp_path)] == [model_id]
        assert [r.id for r in list_models(tmp_path, kind="sdl")] == [model_id]
    for name in broken:
        assert sum(str(tmp_path / name) in m for m in caplog.messages) == 1, name


def test_ids_only_when_paths_are_not_allowed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With allow_paths=False a model is an id of models_dir and nothing else: no absolute
    path, no `..`, no folder relative to the working directory."""
    models, elsewhere = tmp_path / "models", tmp_path / "elsewhere"
    inside = _fake_sdl(models, current_layout())
    outside = _fake_sdl(elsewhere, current_layout())
    assert load_record(inside, models, allow_paths=False).id == inside
    assert load_record(elsewhere / outside, models).id == outside  # the CLI's explicit path
    for ref in (
        str(elsewhere / outside),
        str(elsewhere / outside / "model.json"),
        f"../elsewhere/{outside}",
        f"{inside}/../../elsewhere/{outside}",
    ):
        with pytest.raises(ModelError, match=r"is not a model id .*read from .*models only"):
            load_record(ref, models, allow_paths=False)
    monkeypatch.chdir(elsewhere)  # `outside` is now a folder of the working directory
    assert load_record(outside, models).id == outside
    with pytest.raises(ModelError, match=rf"no model '{outside}' \(an id in .*models\); known: "):
        load_record(outside, models, allow_paths=False)


def test_the_web_apps_driver_names_only_model_ids(tmp_path: Path, tiny_world: BuiltWorld) -> None:
    """make_controller(model_paths=False), as the live session calls it, takes an id only."""
    models, elsewhere = tmp_path / "models", tmp_path / "elsewhere"
    inside = _fake_sdl(models, current_layout())
    outside = _fake_sdl(elsewhere, current_layout())
    ctl = make_controller(f"model:{inside}", tiny_world, models_dir=models, model_paths=False)
    assert ctl.name == f"model:{inside}"
    assert make_controller(f"model:{elsewhere / outside}", tiny_world, models_dir=models)
    with pytest.raises(ModelError, match="is not a model id"):
        make_controller(
            f"model:{elsewhere / outside}", tiny_world, models_dir=models, model_paths=False
        )
