"""Guardrails of a training run: data too small or too one-sided before it starts, and a
result whose validation is far worse than its training after it ends.

Pure functions over the selected episodes and the run's numbers; what they find is a list of
`Finding`s, each saying what is wrong and what to do about it, in the words of the training
page (the CLI prints the same).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from rdlnav.control import COMMANDS
from rdlnav.learning.dataset import DatasetError, EpisodeData

__all__ = [
    "PAPER_FRAMES",
    "DataSummary",
    "Finding",
    "GuardrailCfg",
    "NoEpisodes",
    "check_data",
    "check_result",
    "summarise",
]

PAPER_FRAMES = 5640  # the paper's training set: 5,640 frames of demonstrations
_COLLECT = "collect demonstrations with the expert on the training page"


_OPTIONS = {"ae_episodes": "--ae-episodes", "autoencoder_episodes": "--ae-episodes"}


class NoEpisodes(DatasetError):
    """No episode matches a selector. `str()` speaks to CLI users, `page_text()` to the page."""

    def __init__(self, selector: str, *, field: str = "episodes") -> None:
        self.selector, self.field = selector, field
        option = _OPTIONS.get(field, f"--{field.replace('_', '-')}")
        super().__init__(
            f"no episodes match {selector!r}: record or collect some first "
            f"(rdlnav collect), or change {option}"
        )

    def finding(self) -> Finding:
        """The same, as a warning in the training page's words."""
        return Finding(
            code="no_episodes",
            message=f"no episodes match {self.selector!r}",
            advice=f"{_COLLECT} or drive and record on the drive page, or change the "
            f"{self.field.replace('_', ' ')} field",
        )

    def page_text(self) -> str:
        """The reason in the training page's words."""
        f = self.finding()
        return f"{f.message}: {f.advice}"


@dataclass(frozen=True, kw_only=True)
class GuardrailCfg:
    """Where a warning starts. The paper trained on 5,640 frames of demonstrations."""

    min_frames_memory: int = 2000  # controllers with memory (an Elman layer or an LSTM)
    min_frames: int = 1000  # memoryless controllers (least squares, the MLP)
    min_train_episodes: int = 3
    min_val_episodes: int = 2
    max_command_share: float = 0.80  # one command on more of the training frames than this
    min_command_share: float = 0.03  # one command on fewer of them than this
    max_accuracy_gap: float = 0.25  # validation accuracy this far under training accuracy
    rising_tolerance: float = 0.05  # validation loss up this much over the last third
    max_val_loss_ratio: float = 1.5  # validation loss ending this many times above its best


@dataclass(frozen=True, kw_only=True)
class Finding:
    """One warning: a stable code, what is wrong, and what to do about it."""

    code: str
    message: str
    advice: str

    def as_dict(self) -> dict[str, str]:
        """The JSON form that jobs, models and the API carry."""
        return asdict(self)


@dataclass(frozen=True, kw_only=True)
class DataSummary:
    """The numbers the data checks look at."""

    train_episodes: int
    val_episodes: int
    train_frames: int
    val_frames: int
    command_share: dict[str, float] = field(default_factory=dict)  # "-20", "0", "30"

    def as_dict(self) -> dict[str, Any]:
        """The JSON form."""
        return asdict(self)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _command_name(value: float) -> str:
    return f"{value:+g}°" if value else "0° (straight)"


def summarise(train: Sequence[EpisodeData], val: Sequence[EpisodeData]) -> DataSummary:
    """Episodes, frames and the share of each command (labels snapped) of the training set."""
    labels = np.concatenate([e.commands for e in train]) if train else np.zeros(0)
    snapped = np.array([COMMANDS.snap(float(c)) for c in labels])
    share = {
        f"{c:g}": float(np.mean(snapped == c)) if len(snapped) else 0.0 for c in COMMANDS.values
    }
    return DataSummary(
        train_episodes=len(train),
        val_episodes=len(val),
        train_frames=int(len(labels)),
        val_frames=int(sum(len(e) for e in val)),
        command_share=share,
    )


def _frames(s: DataSummary, memory: bool, cfg: GuardrailCfg) -> list[Finding]:
    least = cfg.min_frames_memory if memory else cfg.min_frames
    frames = s.train_frames + s.val_frames
    if frames >= least:
        return []
    more = max(PAPER_FRAMES - frames, least - frames)
    kind = "a controller with memory" if memory else "this controller"
    return [
        Finding(
            code="few_frames",
            message=f"{frames} frames: too few for {kind} (warning under {least}; the paper "
            f"trained on {PAPER_FRAMES})",
            advice=f"{_COLLECT}: about {more} more frames",
        )
    ]


def _episodes(s: DataSummary, cfg: GuardrailCfg) -> list[Finding]:
    out = []
    if s.train_episodes < cfg.min_train_episodes:
        out.append(
            Finding(
                code="few_episodes",
                message=f"{_count(s.train_episodes, 'training episode')}: the model learns "
                f"from {'one drive' if s.train_episodes == 1 else 'too few drives'}",
                advice=f"{_COLLECT}: it records the drive as several episodes",
            )
        )
    if s.val_episodes == 0:
        out.append(
            Finding(
                code="no_validation",
                message="no validation episodes: nothing shows whether the model learned to "
                "drive or learned these frames by heart, and no epoch is picked on held-out data",
                advice="mark at least 2 episodes as validation (split val) in the labeler, or "
                "select more episodes: 20% of them are held out",
            )
        )
    elif s.val_episodes < cfg.min_val_episodes:
        out.append(
            Finding(
                code="few_validation",
                message=f"{s.val_episodes} validation episode ({s.val_frames} frames): the "
                "validation figures depend on that one drive",
                advice=f"mark at least {cfg.min_val_episodes} episodes as validation (split val) "
                "in the labeler, or select more episodes: 20% of them are held out",
            )
        )
    return out


def _commands(s: DataSummary, cfg: GuardrailCfg) -> list[Finding]:
    if not s.train_frames:
        return []
    out = []
    for name, share in s.command_share.items():
        label = _command_name(float(name))
        if share > cfg.max_command_share:
            out.append(
                Finding(
                    code="one_sided",
                    message=f"{100 * share:.0f}% of the training frames are {label}: a model "
                    "that always gives it scores well without learning to steer",
                    advice=f"{_COLLECT} with noise 0.5 (mistakes and recoveries), or relabel "
                    "in the labeler",
                )
            )
        elif share < cfg.min_command_share:
            out.append(
                Finding(
                    code="rare_command",
                    message=f"{100 * share:.1f}% of the training frames are {label}: too few "
                    "for the model to learn when to give it",
                    advice=f"{_COLLECT} on the train world (its route turns both ways), with "
                    "noise 0.5",
                )
            )
    return out


def check_data(
    train: Sequence[EpisodeData],
    val: Sequence[EpisodeData],
    *,
    memory: bool,
    cfg: GuardrailCfg | None = None,
) -> tuple[DataSummary, list[Finding]]:
    """The data's summary and its warnings: frames, episodes, validation, command shares.

    Args:
        memory: whether the controller keeps state (it needs more frames).
    """
    cfg = cfg or GuardrailCfg()
    s = summarise(train, val)
    return s, [*_frames(s, memory, cfg), *_episodes(s, cfg), *_commands(s, cfg)]


def _rising(
    val_losses: Sequence[tuple[int, float]], tolerance: float
) -> tuple[float, float] | None:
    """(first, last) validation loss of the last third of the epochs, if it rose."""
    if len(val_losses) < 3:
        return None
    last_epoch = val_losses[-1][0]
    tail = [v for e, v in val_losses if e >= last_epoch * 2 / 3]
    if len(tail) < 2:
        tail = [v for _, v in val_losses[-2:]]
    slope = np.polyfit(np.arange(len(tail)), tail, 1)[0] if len(tail) > 2 else tail[1] - tail[0]
    if slope > 0 and tail[-1] > tail[0] * (1 + tolerance):
        return tail[0], tail[-1]
    return None


def check_result(
    metrics: dict[str, Any],
    val_losses: Sequence[tuple[int, float]] = (),
    *,
    cfg: GuardrailCfg | None = None,
) -> list[Finding]:
    """Warnings about a trained model: validation accuracy far under training accuracy, or a
    validation loss that rose over the last third of the epochs.

    Args:
        metrics: train_command_accuracy and val_command_accuracy (None without validation).
        val_losses: (epoch, validation loss) as training reported them, in order.
    """
    cfg = cfg or GuardrailCfg()
    out = []
    tr, va = metrics.get("train_command_accuracy"), metrics.get("val_command_accuracy")
    if tr is not None and va is not None and va < tr - cfg.max_accuracy_gap:
        out.append(
            Finding(
                code="overfit",
                message=f"validation accuracy {100 * va:.0f}% against {100 * tr:.0f}% in "
                "training: the model learned the training frames, not how to drive",
                advice=f"train on more and more varied data ({_COLLECT}), with at least 2 "
                "validation episodes",
            )
        )
    return out + _val_loss(val_losses, cfg)


def _val_loss(val_losses: Sequence[tuple[int, float]], cfg: GuardrailCfg) -> list[Finding]:
    """A validation loss that rose at the end, or ended far above its best."""
    advice = f"more data helps most ({_COLLECT}); fewer epochs give the same model sooner"
    rose = _rising(val_losses, cfg.rising_tolerance)
    if rose is not None:
        message = (
            f"the validation loss rose from {rose[0]:.4g} to {rose[1]:.4g} over the last third "
            "of the epochs (the weights of the best epoch were kept)"
        )
        return [Finding(code="val_loss_rising", message=message, advice=advice)]
    if not val_losses:
        return []
    best_epoch, best = min(val_losses, key=lambda p: p[1])
    end = val_losses[-1][1]
    if best > 0 and end > cfg.max_val_loss_ratio * best:
        message = (
            f"the validation loss was lowest at epoch {best_epoch} ({best:.4g}) and ended "
            f"{end / best:.1f} times higher ({end:.4g}): the model learned these training frames "
            f"by heart after epoch {best_epoch}, whose weights were kept"
        )
        return [Finding(code="val_loss_rose", message=message, advice=advice)]
    return []
