"""Training data from the recorder: episode selection, effective labels, episode-wise splits."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sqlalchemy import Engine, or_
from sqlmodel import Session, col, select

from rdlnav.data import Episode, Frame
from rdlnav.data.labels import effective

__all__ = [
    "DatasetError",
    "EpisodeData",
    "EpisodeSelector",
    "MAX_EPISODE_ID",
    "MAX_ID_RANGES",
    "SelectorError",
    "effective_labels",
    "load_episodes",
    "parse_selector",
    "select_episode_ids",
    "split_episodes",
]

_KEYS = ("world", "tag", "split", "status", "driver", "ids")
# Episode ids are 32-bit INTEGER columns in PostgreSQL: nothing larger can name an episode.
MAX_EPISODE_ID = 2**31 - 1
MAX_ID_RANGES = 256
# as_text lists the ids one by one up to this many, and writes larger selections as ranges.
_LISTED_IDS = 1000

IdRange = tuple[int, int]


class DatasetError(ValueError):
    """The data asked for cannot be used for training; the message says why."""


class SelectorError(DatasetError):
    """An episode selector that cannot be parsed; the message says which part."""


@dataclass(frozen=True, kw_only=True)
class EpisodeSelector:
    """Which episodes to train on. Every given filter must hold; tags must all be present.

    `ids` holds inclusive (first, last) ranges of episode ids, in the order given.
    """

    world: str | None = None
    tags: tuple[str, ...] = ()
    split: str | None = None
    status: tuple[str, ...] = ("complete", "interrupted")
    driver: str | None = None
    ids: tuple[IdRange, ...] = ()

    def as_text(self) -> str:
        """The selector in the syntax parse_selector reads."""
        parts = [f"world={self.world}"] if self.world else []
        parts += [f"tag={t}" for t in self.tags]
        if self.split:
            parts.append(f"split={self.split}")
        parts.append("status=" + "|".join(self.status))
        if self.driver:
            parts.append(f"driver={self.driver}")
        if self.ids:
            parts.append("ids=" + _ids_text(self.ids))
        return ",".join(parts)


def _ids_text(ranges: tuple[IdRange, ...]) -> str:
    if sum(hi - lo + 1 for lo, hi in ranges) <= _LISTED_IDS:
        return "|".join(str(i) for lo, hi in ranges for i in range(lo, hi + 1))
    return "|".join(str(lo) if lo == hi else f"{lo}-{hi}" for lo, hi in ranges)


def _id(digits: str) -> int:
    if len(digits.lstrip("0")) > len(str(MAX_EPISODE_ID)) or int(digits) > MAX_EPISODE_ID:
        raise SelectorError(f"ids: {digits} is beyond the largest episode id, {MAX_EPISODE_ID}")
    return int(digits)


def _ids(text: str) -> tuple[IdRange, ...]:
    parts = text.split("|")
    if len(parts) > MAX_ID_RANGES:
        raise SelectorError(
            f"ids: {len(parts)} ids and ranges; a selector takes at most {MAX_ID_RANGES}"
        )
    out: list[IdRange] = []
    for part in parts:
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", part.strip())
        if not m:
            raise SelectorError(f"ids: {part!r} is not an id or a range like 3-7")
        lo, hi = _id(m[1]), _id(m[2] or m[1])
        if lo > hi:
            raise SelectorError(f"ids: the range {part.strip()} ends before it starts")
        out.append((lo, hi))
    return tuple(out)


def parse_selector(text: str | None) -> EpisodeSelector:
    """Parse `world=train,tag=demo,split=train,status=complete|interrupted,ids=1-4|9`."""
    if not text or text.strip() in ("", "all"):
        return EpisodeSelector()
    fields: dict = {"tags": []}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or key not in _KEYS or not value:
            raise SelectorError(
                f"episode selector: {item!r} is not key=value with a key in {', '.join(_KEYS)}"
            )
        if key == "tag":
            fields["tags"].append(value)
        elif key == "status":
            fields["status"] = tuple(v for v in value.split("|") if v)
        elif key == "ids":
            fields["ids"] = _ids(value)
        else:
            fields[key] = value
    fields["tags"] = tuple(fields["tags"])
    return EpisodeSelector(**fields)


@dataclass(frozen=True, kw_only=True)
class EpisodeData:
    """The frames of one episode that training may use, in order."""

    episode_id: int
    features: np.ndarray  # (T, 100): the perception feature vector, as recorded
    commands: np.ndarray  # (T,) effective labels in degrees
    frame_index: np.ndarray  # (T,) recorded frame indices (gaps where frames were excluded)
    relabelled: int = 0  # frames used whose label the labeler changed
    excluded: int = 0  # frames the labeler left out

    def __len__(self) -> int:
        return len(self.commands)


def effective_labels(
    session: Session, episode_id: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frame indices, commands, included) of an episode, as training must see them.

    The labeler's non-destructive edits (relabelled ranges, excluded frames, trims) are applied
    here, in one place (data.labels.effective), so training code never deals with them.
    """
    labels = effective(session, episode_id)
    return labels.index, labels.command, labels.included


def _matches(ep: Episode, sel: EpisodeSelector) -> bool:
    if sel.world and ep.world != sel.world:
        return False
    if sel.split and ep.split != sel.split:
        return False
    if sel.status and ep.status not in sel.status:
        return False
    if sel.driver and ep.driver != sel.driver:
        return False
    return all(t in (ep.tags or []) for t in sel.tags)


def _candidates(session: Session, selector: EpisodeSelector) -> Sequence[Episode]:
    """The episodes (not deleted) within the selector's ids, in order; the database does the
    id ranges, so a wide range costs nothing more than the episodes that exist in it."""
    query = select(Episode).where(col(Episode.deleted_at).is_(None))
    if selector.ids:
        ids = col(Episode.id)
        clauses = [ids.between(lo, hi) for lo, hi in selector.ids if lo < hi]
        singles = [lo for lo, hi in selector.ids if lo == hi]
        if singles:
            clauses.append(ids.in_(singles))
        query = query.where(or_(*clauses))
    return session.exec(query.order_by(col(Episode.id))).all()


def select_episode_ids(engine: Engine, selector: EpisodeSelector) -> list[int]:
    """Ids of the episodes (not deleted) that the selector picks, in order."""
    with Session(engine) as session:
        return [ep.id for ep in _candidates(session, selector) if _matches(ep, selector)]


def load_episodes(engine: Engine, selector: EpisodeSelector) -> list[EpisodeData]:
    """The selected episodes' features and effective labels (excluded frames dropped)."""
    out = []
    with Session(engine) as session:
        episodes = _candidates(session, selector)
        for ep in episodes:
            if not _matches(ep, selector):
                continue
            labels = effective(session, ep.id)
            index, commands, included = labels.index, labels.command, labels.included
            if included.sum() < 2:  # too short to train on (an empty episode has no frames)
                continue
            rows = session.exec(
                select(Frame.index, Frame.grid, Frame.expert)
                .where(Frame.episode_id == ep.id)
                .order_by(Frame.index)
            ).all()
            feats = np.array(
                [
                    np.concatenate([np.frombuffer(g, "<f4"), np.frombuffer(e, "<f4")])
                    for _, g, e in rows
                ],
                dtype=np.float32,
            ).reshape(len(rows), -1)
            out.append(
                EpisodeData(
                    episode_id=ep.id,
                    features=feats[included],
                    commands=commands[included],
                    frame_index=index[included],
                    relabelled=int(np.sum(included & (labels.command != labels.recorded))),
                    excluded=int(np.sum(~included)),
                )
            )
    return out


def split_episodes(
    episodes: list[EpisodeData], *, val_fraction: float, seed: int
) -> tuple[list[EpisodeData], list[EpisodeData]]:
    """Train / validation split by whole episodes (never by frame)."""
    if len(episodes) < 2 or val_fraction <= 0:
        return list(episodes), []
    order = np.random.default_rng(seed).permutation(len(episodes))
    n_val = max(1, round(val_fraction * len(episodes)))
    n_val = min(n_val, len(episodes) - 1)
    val = [episodes[i] for i in sorted(order[:n_val])]
    train = [episodes[i] for i in sorted(order[n_val:])]
    return train, val
