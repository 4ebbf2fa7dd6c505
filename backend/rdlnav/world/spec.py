"""The world file format: a human-editable TOML document, validated into frozen models.

The format is documented for users in worlds/README.md; this module is its single source of
truth. Every key is checked: an unknown key, a wrong type or a value out of range is refused
with an error that names the file and the key.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError

from rdlnav.world.route import Route, RouteError, check_vertices, expand_fillets

__all__ = [
    "Circle",
    "FailureSpec",
    "GuidelineSpec",
    "Hill",
    "RouteSpec",
    "StartSpec",
    "TerrainSpec",
    "WorldFileError",
    "WorldSpec",
    "load_world_spec",
]

# Sizes a sane world never exceeds; they keep a typo from asking for gigabytes of heightfield.
MAX_TERRAIN_SIDE_M = 400.0
MAX_TERRAIN_CELLS = 6_000_000
MAX_ROUTE_LENGTH_M = 4_000.0
CLOSE_TOLERANCE_M = 0.01

Metres = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Unit = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]
Colour = tuple[Unit, Unit, Unit]  # red, green, blue from 0 to 1


class WorldFileError(ValueError):
    """A world file that cannot be used; the message names the file and the offending key."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


_REFUSED = "world_refused"


def _refuse(why: str, *at: int | str) -> PydanticCustomError:
    """A validation error whose key is the validated field's, followed by `at`."""
    return PydanticCustomError(_REFUSED, "{why}", {"why": why, "at": at})


class Hill(_Strict):
    """A smooth Gaussian bump (positive height) or dip (negative height)."""

    x: Metres
    y: Metres
    radius: Annotated[float, Field(gt=0, le=100)]
    height: Annotated[float, Field(ge=-5, le=5)]


class Circle(_Strict):
    """A round depression: a small hole the robot drives over, or a big pit it must avoid."""

    x: Metres
    y: Metres
    radius: Annotated[float, Field(gt=0, le=20)]
    depth: Annotated[float, Field(gt=0, le=10)]


class TerrainSpec(_Strict):
    """The heightfield: a rough base, hills, small holes and big pits."""

    size: tuple[Positive, Positive]
    center: tuple[Metres, Metres] = (0.0, 0.0)
    resolution: Annotated[float, Field(ge=0.02, le=1.0)] = 0.1
    tile_m: Annotated[float, Field(ge=1.0, le=50.0)] = 4.0
    seed: Annotated[int, Field(ge=0)] = 0
    roughness_amplitude: Annotated[float, Field(ge=0, le=1.0)] = 0.03
    roughness_scale: Annotated[float, Field(gt=0, le=20.0)] = 0.4
    smooth_band_m: Annotated[float, Field(ge=0, le=5.0)] = 0.9
    color: Colour = (0.45, 0.37, 0.27)
    hills: Annotated[list[Hill], Field(max_length=500)] = []
    holes: Annotated[list[Circle], Field(max_length=2000)] = []
    pits: Annotated[list[Circle], Field(max_length=500)] = []

    @field_validator("size")
    @classmethod
    def _size_bounded(cls, size: tuple[float, float]) -> tuple[float, float]:
        if max(size) > MAX_TERRAIN_SIDE_M:
            raise ValueError(f"each side must be at most {MAX_TERRAIN_SIDE_M} m")
        return size

    @model_validator(mode="after")
    def _cells_bounded(self) -> TerrainSpec:
        cells = (self.size[0] / self.resolution) * (self.size[1] / self.resolution)
        if cells > MAX_TERRAIN_CELLS:
            raise ValueError(
                f"size/resolution gives {cells:,.0f} heightfield cells, more than "
                f"{MAX_TERRAIN_CELLS:,}; use a coarser resolution or a smaller terrain"
            )
        return self


class RouteSpec(_Strict):
    """The wall: a closed polyline, listed in the direction of travel, robot on its left.

    Each vertex is [x, y] or [x, y, r]: r > 0 rounds that corner into an arc of radius r.
    """

    points: Annotated[
        list[tuple[Metres, Metres] | tuple[Metres, Metres, NonNegative]], Field(max_length=2000)
    ]
    wall_height: Annotated[float, Field(gt=0, le=5)] = 0.6
    wall_thickness: Annotated[float, Field(gt=0, le=2)] = 0.15
    wall_color: Colour = (0.62, 0.62, 0.66)
    desired_offset_m: Annotated[float, Field(gt=0, le=10)] = 0.95

    @field_validator("points")
    @classmethod
    def _closed(cls, points: list[tuple[float, ...]]) -> list[tuple[float, ...]]:
        if len(points) < 4:
            raise ValueError(
                "a closed route needs at least 3 distinct vertices plus the closing one"
            )
        (x0, y0), (xn, yn) = points[0][:2], points[-1][:2]
        gap = math.hypot(xn - x0, yn - y0)
        if gap > CLOSE_TOLERANCE_M:
            raise ValueError(
                f"the route does not close: the last vertex ({xn}, {yn}) is {gap:.2f} m from "
                f"the first ({x0}, {y0}); repeat the first vertex at the end"
            )
        try:
            check_vertices(points)
            length = Route(expand_fillets(points)).length
        except RouteError as e:
            raise _refuse(str(e), *(() if e.index is None else (e.index,))) from None
        if length > MAX_ROUTE_LENGTH_M:
            raise _refuse(f"the route is {length:,.0f} m long; at most {MAX_ROUTE_LENGTH_M:,.0f} m")
        return points


class GuidelineSpec(_Strict):
    """The coloured line painted on the ground beside the wall, on the robot's side."""

    color: Colour = (1.0, 0.85, 0.0)
    offset_m: Annotated[float, Field(gt=0, le=5)] = 0.45
    width_m: Annotated[float, Field(gt=0, le=1)] = 0.1


class StartSpec(_Strict):
    """A start pose on the route: arc length s from the first vertex, offset from the wall."""

    s: NonNegative
    offset_m: Annotated[float, Field(gt=0, le=10)] | None = None


class FailureSpec(_Strict):
    """Thresholds of the failure counters; see worlds/README.md."""

    near_m: Annotated[float, Field(gt=0, le=10)] = 0.7
    far_m: Annotated[float, Field(gt=0, le=20)] = 2.4
    lost_after_steps: Annotated[int, Field(ge=1, le=100_000)] = 110
    tilt_deg: Annotated[float, Field(gt=0, lt=180)] = 40.0
    fall_depth_m: Annotated[float, Field(gt=0, le=10)] = 0.22

    @model_validator(mode="after")
    def _band_ordered(self) -> FailureSpec:
        if self.near_m >= self.far_m:
            raise ValueError(f"near_m ({self.near_m}) must be smaller than far_m ({self.far_m})")
        return self


class WorldSpec(_Strict):
    """One world file."""

    name: Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    terrain: TerrainSpec
    route: RouteSpec
    guideline: GuidelineSpec = GuidelineSpec()
    starts: Annotated[list[StartSpec], Field(min_length=1, max_length=1000)]
    failures: FailureSpec = FailureSpec()

    @model_validator(mode="after")
    def _coherent(self) -> WorldSpec:
        if self.guideline.offset_m >= self.failures.far_m:
            raise ValueError(
                "guideline.offset_m must lie inside the admissible band (< failures.far_m)"
            )
        (cx, cy), (w, h) = self.terrain.center, self.terrain.size
        for i, (x, y, *_) in enumerate(self.route.points):
            if abs(x - cx) > w / 2 or abs(y - cy) > h / 2:
                raise _refuse(
                    f"({x:g}, {y:g}) lies outside the terrain, which spans x from {cx - w / 2:g} "
                    f"to {cx + w / 2:g} and y from {cy - h / 2:g} to {cy + h / 2:g}",
                    "route",
                    "points",
                    i,
                )
        return self


def _format_loc(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _explain(path: Path, err: ValidationError) -> WorldFileError:
    lines = []
    for e in err.errors():
        at = e.get("ctx", {}).get("at", ()) if e["type"] == _REFUSED else ()
        key = _format_loc((*e["loc"], *at))
        msg = "unknown key" if e["type"] == "extra_forbidden" else e["msg"]
        lines.append(f"{path}: {key}: {msg}")
    return WorldFileError("\n".join(lines))


MAX_WORLD_FILE_BYTES = 1 << 20  # the shipped worlds are ~5 KB; anything near this is hostile
# Python's TOML parser keeps every prefix of a dotted key, so one key of n parts costs memory
# in n squared (a 200 KB line `a.a.a...` takes 20 GB). A world's keys have two or three parts.
MAX_KEY_PARTS = 8
MAX_NESTING = 16
MAX_LINE_CHARS = 10_000
_BARE = r"A-Za-z0-9_\-"
_KEY_PART = rf"""(?:[{_BARE}]++|"(?:[^"\\\n]|\\.)*+"|'[^'\n]*+')"""
# A run of dotted key parts, searched everywhere (strings and comments too), so that no key
# can hide from it; a chain starts only where a key part may start, which keeps it linear.
_LONG_KEY = re.compile(
    rf"(?<![{_BARE}\\]){_KEY_PART}(?:[ \t]*+\.[ \t]*+{_KEY_PART}){{{MAX_KEY_PARTS},}}"
)
_BRACKET = re.compile(r"[\[\]{}]")


def _line_of(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def _check_text(path: Path, text: str) -> None:
    """Refuse text whose shape would make the TOML parser run away, naming the line."""
    lines = text.split("\n")
    longest = max(range(len(lines)), key=lambda i: len(lines[i]))
    if len(lines[longest]) > MAX_LINE_CHARS:
        raise WorldFileError(
            f"{path}: line {longest + 1}: {len(lines[longest])} characters long; at most "
            f"{MAX_LINE_CHARS} to a line (break long arrays over several lines)"
        )
    if key := _LONG_KEY.search(text):
        parts, shown = len(re.findall(_KEY_PART, key[0])), key[0][:40]
        raise WorldFileError(
            f"{path}: line {_line_of(text, key.start())}: a dotted key of {parts} parts "
            f"({shown}{'...' if shown != key[0] else ''}); a key has at most {MAX_KEY_PARTS}"
        )
    depth = 0
    for bracket in _BRACKET.finditer(text):  # strings and comments count too, as above
        depth = depth + 1 if bracket[0] in "[{" else max(depth - 1, 0)
        if depth > MAX_NESTING:
            raise WorldFileError(
                f"{path}: line {_line_of(text, bracket.start())}: arrays or tables nested "
                f"more than {MAX_NESTING} deep"
            )


def load_world_spec(path: Path) -> WorldSpec:
    """Read and validate one world file; raises WorldFileError naming the file and key."""
    try:
        size = path.stat().st_size
        if size > MAX_WORLD_FILE_BYTES:
            raise WorldFileError(
                f"{path}: {size} bytes; a world file is at most {MAX_WORLD_FILE_BYTES} bytes"
            )
        text = path.read_text(encoding="utf-8")
        _check_text(path, text)
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise WorldFileError(f"{path}: not valid TOML: {e}") from None
    except RecursionError:
        raise WorldFileError(
            f"{path}: not valid TOML: arrays or tables nested too deeply"
        ) from None
    except (OSError, UnicodeDecodeError) as e:
        raise WorldFileError(f"{path}: cannot read: {e}") from None
    try:
        return WorldSpec.model_validate(raw)
    except ValidationError as e:
        raise _explain(path, e) from None
