"""The model registry: models/<id>/model.safetensors plus model.json; never a pickle.

model.json records what a model needs to be used correctly: its kind and config, the feature
layout (names and hash) and normalisation it was trained with, the dataset selection, metrics
and creation time. Loading refuses a model whose layout differs from the running perception,
and a model whose files are damaged: every refusal is a ModelError naming the file and what
is wrong with it.
"""

from __future__ import annotations

import json
import logging
import math
import re
import secrets
from collections.abc import Callable, Mapping, Sequence
from dataclasses import MISSING, asdict, dataclass, field, fields
from datetime import UTC, datetime
from pathlib import Path
from types import UnionType
from typing import Any, get_args, get_origin, get_type_hints

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file
from torch import nn

from rdlnav.perception import PerceptionCfg
from rdlnav.perception.features import feature_names

__all__ = [
    "MAX_JSON_BYTES",
    "MAX_JSON_NESTING",
    "MAX_WEIGHTS_BYTES",
    "ModelError",
    "ModelRecord",
    "current_layout",
    "list_models",
    "load_record",
    "load_tensors",
    "load_weights",
    "require",
    "require_vector",
    "require_widths",
    "save_model",
]

log = logging.getLogger(__name__)

_ID = re.compile(r"[a-z0-9-]{1,80}")  # what _new_id makes; never a path
MAX_JSON_BYTES = 4 << 20  # a trained model's model.json is ~10 KB; its episode ids make it grow
MAX_JSON_NESTING = 16  # a model.json nests four deep
MAX_WEIGHTS_BYTES = 256 << 20  # the paper's networks take ~150 KB


class ModelError(ValueError):
    """A model that cannot be found or used; the message says why."""


def current_layout(cfg: PerceptionCfg | None = None) -> dict[str, Any]:
    """The feature layout of the running perception code."""
    cfg = cfg or PerceptionCfg()
    return {"hash": cfg.layout_hash(), "names": feature_names(cfg)}


@dataclass(kw_only=True)
class ModelRecord:
    """The JSON side of a registered model."""

    id: str
    kind: str
    config: dict[str, Any]
    layout: dict[str, Any]
    normalisation: dict[str, Any]
    dataset: dict[str, Any]
    metrics: dict[str, Any] = field(default_factory=dict)
    created_at: str = field(default_factory=lambda: datetime.now(UTC).isoformat())
    autoencoder_id: str | None = None
    # A model that comes with the project (models/shipped/), and its model card (Markdown):
    # the data, seed and recipe that made it and its evaluation on the Test world.
    shipped: bool = False
    card: str = ""
    path: str = ""

    def check_layout(self, layout: dict[str, Any] | None = None) -> None:
        """Raise ModelError if the model was trained on another feature layout."""
        layout = layout or current_layout()
        if self.layout.get("hash") != layout["hash"]:
            theirs, ours = self.layout.get("names"), layout["names"]
            theirs = theirs if isinstance(theirs, list) else []
            diff = next(
                (
                    f"{i}: {a!r} != {b!r}"
                    for i, (a, b) in enumerate(zip(theirs, ours, strict=False))
                    if a != b
                ),
                f"{len(theirs)} vs {len(ours)} features",
            )
            raise ModelError(
                f"model {self.id} was trained on feature layout {self.layout.get('hash')}, but "
                f"this perception produces {layout['hash']} (first difference: {diff}); "
                f"retrain it on recordings made with the current perception"
            )


_HINTS = get_type_hints(ModelRecord)


def _new_id(kind: str) -> str:
    stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    return f"{kind}-{stamp}-{secrets.token_hex(3)}"


def save_model(
    models_dir: Path, *, kind: str, tensors: dict[str, torch.Tensor], **meta: Any
) -> ModelRecord:
    """Write a new model and return its record."""
    record = ModelRecord(id=_new_id(kind), kind=kind, **meta)
    folder = models_dir / record.id
    folder.mkdir(parents=True, exist_ok=False)
    save_file(
        {k: v.detach().contiguous() for k, v in tensors.items()}, str(folder / "model.safetensors")
    )
    record.path = str(folder)
    (folder / "model.json").write_text(json.dumps(asdict(record), indent=2))
    return record


def load_record(ref: str | Path, models_dir: Path, *, allow_paths: bool = True) -> ModelRecord:
    """A model by id (in models_dir) or by path to its folder or its model.json.

    Args:
        allow_paths: False for a request from outside (the web app): then only an id is
            taken, and only models_dir is read.
    """
    ref_s = str(ref)
    if _ID.fullmatch(ref_s) and (models_dir / ref_s).is_dir():
        return _read_record(models_dir / ref_s)
    if not allow_paths and not _ID.fullmatch(ref_s):
        raise ModelError(
            f"{ref_s!r} is not a model id (lowercase letters, digits and dashes); models are "
            f"read from {models_dir} only"
        )
    p = Path(ref_s)
    folder = p.parent if p.name == "model.json" else p
    if not allow_paths or not (folder / "model.json").is_file():
        known = ", ".join(r.id for r in list_models(models_dir)[:10]) or "none yet"
        where = f"an id in {models_dir}" + (" or a model folder" if allow_paths else "")
        raise ModelError(f"no model {ref_s!r} ({where}); known: {known}")
    return _read_record(folder)


def _read_record(folder: Path) -> ModelRecord:
    """The record in `folder`/model.json, every key it must have there and of its type."""
    path = folder / "model.json"
    data = _read_json(path)
    for f in fields(ModelRecord):
        if f.name == "path":
            continue  # where the folder is now, not where it was written
        if f.name not in data:
            if f.default is MISSING and f.default_factory is MISSING:
                raise ModelError(f"{path}: missing key {f.name!r}")
        elif not isinstance(data[f.name], types := _types(f.name)):
            raise ModelError(f"{path}: {f.name!r} is {_a(data[f.name])}, not {_names(types)}")
    unknown = sorted(set(data) - {f.name for f in fields(ModelRecord)})
    if unknown:
        raise ModelError(f"{path}: unknown key {unknown[0]!r}")
    return ModelRecord(**(data | {"path": str(folder)}))


def _read_json(path: Path) -> dict[str, Any]:
    """A JSON object of at most MAX_JSON_BYTES, nested at most MAX_JSON_NESTING deep, its
    numbers finite."""
    try:
        size = path.stat().st_size
        text = path.read_text(encoding="utf-8") if size <= MAX_JSON_BYTES else None
    except (OSError, UnicodeDecodeError) as e:
        raise ModelError(f"{path}: cannot read: {e}") from None
    if text is None:
        raise ModelError(f"{path}: {size} bytes; a model.json is at most {MAX_JSON_BYTES}")
    try:
        data = json.loads(text)
    except RecursionError:  # nested deeper than the parser goes
        raise ModelError(f"{path}: {_TOO_DEEP}") from None
    except ValueError as e:
        raise ModelError(f"{path}: not valid JSON: {e}") from None
    if not isinstance(data, dict):
        raise ModelError(f"{path}: {_a(data)}, not a JSON object")
    problem = _odd_values(data)
    if problem:
        raise ModelError(f"{path}: {problem}")
    return data


_TOO_DEEP = f"arrays or objects nested more than {MAX_JSON_NESTING} deep"


def _odd_values(data: dict[str, Any]) -> str | None:
    """What makes parsed JSON unfit to keep: nesting deeper than MAX_JSON_NESTING, or a NaN or
    infinite number; None if nothing. Walks without recursion."""
    todo: list[tuple[dict[str, Any] | list[Any], int]] = [(data, 1)]
    while todo:
        v, depth = todo.pop()
        if depth > MAX_JSON_NESTING:
            return _TOO_DEEP
        for c in v.values() if isinstance(v, dict) else v:
            if isinstance(c, dict | list):
                todo.append((c, depth + 1))
            elif isinstance(c, float) and not math.isfinite(c):
                return f"a number is {c}; a model keeps finite numbers only"
    return None


def _types(name: str) -> tuple[type, ...]:
    """The types that field `name` of a record may hold in model.json."""
    hint = _HINTS[name]
    options = get_args(hint) if isinstance(hint, UnionType) else (hint,)
    return tuple(get_origin(o) or o for o in options)


def _names(types: tuple[type, ...]) -> str:
    return " or ".join(_a_type(t) for t in types)


def _a(value: Any) -> str:
    return _a_type(type(value))


def _a_type(t: type) -> str:
    """How a message names a JSON value's type: "null", "a list", "an int"."""
    if t is type(None):
        return "null"
    return f"{'an' if t.__name__[0] in 'aeiou' else 'a'} {t.__name__}"


def require(record: ModelRecord, key: str, kind: type | tuple[type, ...]) -> Any:
    """The value at the dotted `key` of a record ("config.n_inputs"), of type `kind`, or a
    ModelError naming model.json and the key."""
    path = Path(record.path) / "model.json"
    first, *rest = key.split(".")
    value: Any = getattr(record, first)
    for i, part in enumerate(rest):
        if not isinstance(value, dict) or part not in value:
            where = ".".join([first, *rest[:i]])
            raise ModelError(f"{path}: missing key {part!r} in {where!r}")
        value = value[part]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        raise ModelError(f"{path}: {key!r} is {_a(value)}, not {_names(kinds)}")
    return value


def require_vector(record: ModelRecord, key: str, n: int) -> np.ndarray:
    """The list of `n` finite numbers at the dotted `key` of a record, as float32."""
    values = require(record, key, list)
    path = Path(record.path) / "model.json"
    ok = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
    if not ok or len(values) != n:
        raise ModelError(f"{path}: {key!r} must be {n} numbers, got {_summary(values)}")
    return np.array(values, np.float32)


def require_widths(record: ModelRecord, widths: Sequence[Any], n_in: int) -> tuple[int, ...]:
    """An encoder's layer widths as the record gives them, once they are positive whole
    numbers and the first is `n_in`, the values the encoder takes."""
    ok = all(isinstance(w, int) and not isinstance(w, bool) and w > 0 for w in widths)
    if not ok or not widths or widths[0] != n_in:
        raise ModelError(
            f"{Path(record.path) / 'model.json'}: 'config.autoencoder.widths' is "
            f"{list(widths)}; an encoder's widths are positive and the first is {n_in}, the "
            f"depth grid's values"
        )
    return tuple(widths)


def _summary(values: list[Any]) -> str:
    odd = next((v for v in values if not isinstance(v, int | float) or isinstance(v, bool)), None)
    counted = f"{len(values)} value" + ("" if len(values) == 1 else "s")
    return counted + ("" if odd is None else f", one of them {_a(odd)}")


def load_tensors(record: ModelRecord) -> dict[str, torch.Tensor]:
    """The weights of a model (safetensors only)."""
    path = Path(record.path) / "model.safetensors"
    if not path.is_file():
        raise ModelError(f"{path}: missing; a model is safetensors plus model.json")
    try:
        size = path.stat().st_size
        if size > MAX_WEIGHTS_BYTES:
            raise ModelError(f"{path}: {size} bytes; weights are at most {MAX_WEIGHTS_BYTES}")
        return load_file(str(path))
    except (SafetensorError, OSError) as e:
        raise ModelError(f"{path} is not a safetensors file: {e}") from None


def load_weights(
    record: ModelRecord, parts: Mapping[str, Callable[[], nn.Module]]
) -> dict[str, torch.Tensor]:
    """A model's tensors, once those under each prefix of `parts` ("head.", say) are exactly
    the state of the network that the prefix's factory builds; ModelError names what is not.

    The factories run on the meta device: they take no memory and draw no random numbers, so
    a config that asks for a huge network is refused before anything is built.
    """
    tensors = load_tensors(record)
    for prefix, build in parts.items():
        have = {k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)}
        _check_part(record, prefix, _shapes(record, build), have)
    return tensors


def _shapes(record: ModelRecord, build: Callable[[], nn.Module]) -> dict[str, tuple[int, ...]]:
    try:
        with torch.device("meta"):
            state = build().state_dict()
    except (TypeError, ValueError, RuntimeError, OverflowError) as e:
        raise ModelError(f"model {record.id}: its config builds no network: {e}") from None
    return {k: tuple(v.shape) for k, v in state.items()}


def _check_part(
    record: ModelRecord,
    prefix: str,
    expected: dict[str, tuple[int, ...]],
    have: dict[str, torch.Tensor],
) -> None:
    for k, shape in expected.items():
        tensor = f"model {record.id}: tensor {prefix}{k}"
        t = have.get(k)
        if t is None:
            raise ModelError(f"{tensor} is missing")
        if tuple(t.shape) != shape:
            raise ModelError(f"{tensor} has shape {tuple(t.shape)}, the network expects {shape}")
        if not t.is_floating_point():
            raise ModelError(f"{tensor} is {t.dtype}, not floating point")
        if not bool(torch.isfinite(t).all()):
            raise ModelError(f"{tensor} holds NaN or infinity")
    extra = sorted(set(have) - set(expected))
    if extra:
        raise ModelError(f"model {record.id}: tensor {prefix}{extra[0]} is no part of the network")


_warned: set[str] = set()  # the broken folders already logged


def list_models(models_dir: Path, kind: str | None = None) -> list[ModelRecord]:
    """Registered models, newest first; a folder whose model.json cannot be read is left out
    (and logged once)."""
    out = []
    for j in models_dir.glob("*/model.json"):
        try:
            rec = _read_record(j.parent)
        except ModelError as e:
            if str(e) not in _warned:
                _warned.add(str(e))
                log.warning("models: leaving out %s: %s", j.parent, e)
            continue
        if kind is None or rec.kind == kind:
            out.append(rec)
    return sorted(out, key=lambda r: r.created_at, reverse=True)
