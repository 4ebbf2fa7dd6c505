"""Write a world spec as a commented TOML world file that loads back to the same spec."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence

import numpy as np
from pydantic import BaseModel

from rdlnav.world.route import Route, expand_fillets
from rdlnav.world.spec import Circle, Hill, WorldSpec

__all__ = ["COMMENTS", "world_toml"]

COMMENTS: Mapping[str, str] = {
    "hills": "Gentle hills along the route, and steep ones farther out where a robot that "
    "strays loses balance.",
    "holes": "Small holes: the robot drives over them. Some are wide enough to look like pits "
    "from afar.",
    "pits": "Big pits on or beside the path, many just past corners where they leave the view "
    "early.",
    "points": "The wall, in the direction of travel; the robot drives on its left. [x, y] or "
    "[x, y, corner radius].",
    "starts": "Start poses: arc length along the route from its first vertex (m).",
}
_LISTS = ("hills", "holes", "pits")


def _num(v: float | int) -> str:
    """A TOML number that reads back as the same float."""
    if isinstance(v, bool) or not isinstance(v, float):
        return str(v)
    text = repr(v)
    return text[:-2] if text.endswith(".0") else text


def _value(v: object) -> str:
    """A TOML literal for a string, number or (nested) tuple of numbers."""
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, Sequence):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return _num(v)  # type: ignore[arg-type]


def _keys(model: BaseModel, skip: Sequence[str] = ()) -> list[str]:
    """`key = value` lines for the fields of a model that are not None or skipped."""
    data = model.model_dump()
    return [f"{k} = {_value(v)}" for k, v in data.items() if k not in skip and v is not None]


def _comment(text: str) -> list[str]:
    return [f"# {text}"] if text else []


def _located(items: Sequence[Circle | Hill], route: Route) -> list[str]:
    """Inline tables, one a line, each with its arc length and distance from the wall."""
    if not items:
        return []
    s, d = route.project(np.array([(c.x, c.y) for c in items]))
    lines = []
    for item, si, di in zip(items, s, d, strict=True):
        table = ", ".join(f"{k} = {_num(v)}" for k, v in item.model_dump().items())
        lines.append(f"  {{ {table} }},  # s = {si:.1f} m, {di:.2f} m from the wall")
    return lines


def world_toml(spec: WorldSpec, comments: Mapping[str, str] = COMMENTS) -> str:
    """The world file of `spec`: every key written, pits, holes and hills located on the route."""
    route = Route(expand_fillets(spec.route.points))
    out = [*_comment(spec.description), f"name = {_value(spec.name)}"]
    out += [f"description = {_value(spec.description)}", "", "[terrain]"]
    out += _keys(spec.terrain, skip=_LISTS)
    for key in _LISTS:
        items = getattr(spec.terrain, key)
        out += ["", *_comment(comments.get(key, "")), f"{key} = ["]
        out += [*_located(items, route), "]"]
    out += ["", "[route]", *_comment(comments.get("points", "")), "points = ["]
    out += [f"  {_value(p)}," for p in spec.route.points] + ["]"]
    out += _keys(spec.route, skip=("points",))
    out += ["", "[guideline]", *_keys(spec.guideline), ""]
    out += _comment(comments.get("starts", ""))
    for start in spec.starts:
        out += ["[[starts]]", *_keys(start)]
    out += ["", "[failures]", *_keys(spec.failures)]
    return "\n".join(out) + "\n"
