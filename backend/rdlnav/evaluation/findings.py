"""The report's findings: sentences that follow from a reproduction's numbers.

Each finding is a function of the numbers, in the order the report gives them; one whose
condition does not hold in this run says nothing. The last says what the training choices
rest on, which no run's numbers change.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from rdlnav.evaluation.pits import falls_by_pit, pits_met
from rdlnav.evaluation.stats import percent, permutation_p
from rdlnav.evaluation.table import PAPER, label
from rdlnav.learning.kinds import (
    ENCODERLESS,
    END_TO_END,
    LINEAR,
    MEMORYLESS,
    METHOD,
    PAPER_KINDS,
)
from rdlnav.world.spec import WorldSpec

__all__ = ["findings"]


@dataclass(frozen=True, kw_only=True)
class _Numbers:
    """What the findings are read from, per controller kind."""

    falls: dict[str, float]  # mean falls per run
    std: dict[str, float]  # their run-to-run spread
    near: dict[str, float]  # mean too-near-wall steps per run
    near_std: dict[str, float]
    outer: dict[str, int]  # falls at outer pits, over all runs
    met: dict[str, dict[str, Any]]  # pits met per run and the share fallen into
    demo_frames: int
    p_falls: dict[str, float | None]  # permutation test of each kind's falls against RDL's
    p_near: dict[str, float | None]  # and of its too-near steps

    def p(self, kind: str, *, near: bool = False, before: str = "; ", after: str = "") -> str:
        """The permutation test's p of `kind` against RDL as the findings say it, between
        `before` and `after`; "" without one."""
        p = (self.p_near if near else self.p_falls).get(kind)
        return "" if p is None else f"{before}permutation test over the seeds p = {p:.3f}{after}"

    def has(self, *kinds: str) -> bool:
        """Every one of `kinds` was evaluated."""
        return all(k in self.falls for k in kinds)


def _against_rdl(cells: Mapping[str, Any]) -> dict[str, float | None]:
    """Each kind's permutation p against RDL in one row of Table I (None without RDL)."""
    rdl = cells.get(METHOD, {}).get("seed_means")
    if rdl is None:
        return {}
    return {k: permutation_p(c["seed_means"], rdl) for k, c in cells.items() if "seed_means" in c}


def _numbers(doc: Mapping[str, Any], spec: WorldSpec) -> _Numbers:
    cells = {r["key"]: r["cells"] for r in doc["table"]["rows"]}
    runs = {k: v["runs"] for k, v in doc["controllers"].items()}
    return _Numbers(
        p_falls=_against_rdl(cells["falling"]),
        p_near=_against_rdl(cells["too_near_wall"]),
        falls={k: v["mean"] for k, v in cells["falling"].items()},
        std={k: v["std"] for k, v in cells["falling"].items()},
        near={k: v["mean"] for k, v in cells["too_near_wall"].items()},
        near_std={k: v["std"] for k, v in cells["too_near_wall"].items()},
        outer={k: falls_by_pit(spec, r)["outer"] for k, r in runs.items()},
        met=pits_met(spec, runs),
        demo_frames=doc["data"]["demo_frames"],
    )


def _memory(n: _Numbers) -> str | None:
    """Whether the memoryless ablation falls more than the recurrent controllers."""
    if not n.has(*PAPER_KINDS):
        return None
    f, s = n.falls, n.std
    recurrent = min(f[METHOD], f[END_TO_END])
    if n.has(MEMORYLESS) and f[MEMORYLESS] <= recurrent + s[METHOD] + s[END_TO_END]:
        return (
            "- **Memory does not separate the controllers here.** The MLP without memory "
            "(the MLP-LSTM with its LSTM replaced by a feedforward layer, trained the same "
            f"way) fell {f[MEMORYLESS]:.1f} +- {s[MEMORYLESS]:.1f} times a run, no more than "
            f"the recurrent controllers beyond the spread (RDL {f[METHOD]:.1f}, "
            f"MLP-LSTM {f[END_TO_END]:.1f}). At the outer pits, where avoiding the "
            "pit ahead needs the memory of one that has left the view, it fell "
            f"{n.outer[MEMORYLESS]} times in all, against {n.outer[END_TO_END]} for the MLP-LSTM "
            f"and {n.outer[METHOD]} for RDL (the table above). At the other pits a nonlinear "
            "net that sees the whole depth grid finds what it needs in the current frame, "
            "or in where the robot now is: having swerved out, it sees itself far from the "
            "wall and holds that line past the pit. So Basic SDL's "
            f"{f[LINEAR]:.1f} falls come from its linear map of 20 autoencoder and 4 "
            "expert features, not from a lack of memory, and this run cannot show that "
            "memory is what cuts falls."
        )
    if f[LINEAR] > max(f[METHOD], f[END_TO_END]):
        ablation = (
            f" and the MLP without memory {f[MEMORYLESS]:.1f}, more than the recurrent ones "
            "beyond the spread"
            if n.has(MEMORYLESS)
            else " (no memoryless ablation in this run: linearity could explain it too)"
        )
        return (
            f"- **Memory avoids pits.** Basic SDL fell {f[LINEAR]:.1f} times a run"
            f"{ablation}; the recurrent controllers {f[METHOD]:.1f} (RDL) and "
            f"{f[END_TO_END]:.1f} (MLP-LSTM)."
        )
    return None


def _rdl_against_mlp_lstm(n: _Numbers) -> str | None:
    """RDL and the MLP-LSTM within each other's spread, unlike in the paper."""
    f, s = n.falls, n.std
    if not n.has(*PAPER_KINDS) or abs(f[METHOD] - f[END_TO_END]) > max(s[METHOD], s[END_TO_END]):
        return None
    how = "more" if f[METHOD] > f[END_TO_END] else "less"
    return (
        f"- **RDL falls {how} often than the MLP-LSTM here, within the run-to-run "
        f"spread** ({f[METHOD]:.1f} +- {s[METHOD]:.1f} and {f[END_TO_END]:.1f} "
        f"+- {s[END_TO_END]:.1f}{n.p(END_TO_END)}), unlike the paper's "
        f"{PAPER[METHOD]['falling']:g} and {PAPER[END_TO_END]['falling']:g}: an MLP-LSTM "
        "trained end to end on the 96-value depth grid avoids the pits from these "
        f"{n.demo_frames} frames. What it lacks is the guideline "
        f"features: it is too near the wall {n.near[END_TO_END]:.1f} steps a run against "
        f"RDL's {n.near[METHOD]:.1f}{n.p(END_TO_END, near=True, before=' (', after=')')}, "
        "the paper's ordering."
    )


def _encoder(n: _Numbers) -> str | None:
    """What RDL's autoencoder costs or buys, from the ablation that feeds the grid instead."""
    if not n.has(ENCODERLESS, METHOD):
        return None
    g, r = n.falls[ENCODERLESS], n.falls[METHOD]
    spread = n.std[ENCODERLESS] + n.std[METHOD]
    if r - g > spread:
        verdict = "fewer than RDL beyond the spread: the 20 frozen encoder features lose pits"
    elif g - r > spread:
        verdict = "more than RDL beyond the spread: the encoder's features help it avoid pits"
    else:
        verdict = f"against RDL's {r:.1f}, within the spread"
    wall = ""
    near_g, near_r = n.near[ENCODERLESS], n.near[METHOD]
    if near_g > near_r + n.near_std[METHOD] + n.near_std[ENCODERLESS]:
        wall = (
            f" But it was too near the wall {near_g:.1f} steps a run against RDL's "
            f"{near_r:.1f}{n.p(ENCODERLESS, near=True, before=' (', after=')')}: the encoder's "
            "features keep the wall better than the raw grid."
        )
    return (
        "- **What the autoencoder does.** RDL without it (the same Elman layer fed the 96 "
        f"standardised grid values and the 4 expert features) fell {g:.1f} +- "
        f"{n.std[ENCODERLESS]:.1f} times a run, {verdict}{n.p(ENCODERLESS)}.{wall}"
    )


def _pits_met(n: _Numbers) -> str | None:
    """Pits met per run, and which of RDL and the MLP-LSTM falls into more of them."""
    if not all(k in n.met for k in PAPER_KINDS):
        return None
    listing = ", ".join(
        f"{label(k)} {v['per_run']:.1f} ({percent(v['fall_rate'])} fallen into)"
        for k, v in n.met.items()
    )
    out = (
        "- **Pits met.** Falls count per run, and a controller that leaves the route (or is "
        f"lost and put back) meets fewer pits. Pits met per run: {listing}."
    )
    rdl, mlp_lstm = n.met[METHOD]["fall_rate"], n.met[END_TO_END]["fall_rate"]
    if rdl is None or mlp_lstm is None:
        return out
    if rdl == mlp_lstm:
        return out + " RDL falls into the same share of the pits it meets as the MLP-LSTM."
    than = "fewer" if rdl < mlp_lstm else "more"
    return out + f" RDL falls into {than} of the pits it meets than the MLP-LSTM."


def _sdl_near(n: _Numbers) -> str | None:
    """Basic SDL keeps off the wall better than RDL."""
    if not (LINEAR in n.near and METHOD in n.near and n.near[LINEAR] < n.near[METHOD]):
        return None
    return (
        f"- **Basic SDL is rarely too near the wall** ({n.near[LINEAR]:.1f} steps a run; the "
        f"paper's SDL: {PAPER[LINEAR]['too_near_wall']:g}). A linear map of the guideline's "
        "position steers like a proportional controller and rounds the corners. The recurrent "
        "controllers' too-near events are near corners of the wall (the table above; in the "
        "figures, the sharp convex ones, which they cut)."
    )


def _training_choices(_n: _Numbers) -> str:
    """The training choices the numbers rest on."""
    return (
        "- **Training choices this rests on** (each made on validation episodes of the Train "
        "world, never on the Test world): RDL standardises its 24 inputs and uses weight decay "
        "1e-3 (at 1e-5 its validation loss was lowest at epoch ~20 and early stopping kept a "
        "barely trained model that fell 5.8 +- 4.0 times a run in an earlier reproduction); "
        "MLP-LSTM has one output unit "
        "per command and cross-entropy, as the paper describes its baseline; demonstrations are "
        "labelled with the expert's intention while its noise steers (clean labels), so mistakes "
        "and recoveries are seen but not imitated."
    )


_FINDINGS: tuple[Callable[[_Numbers], str | None], ...] = (
    _memory,
    _rdl_against_mlp_lstm,
    _encoder,
    _pits_met,
    _sdl_near,
    _training_choices,
)


def findings(doc: Mapping[str, Any], spec: WorldSpec) -> list[str]:
    """The findings that hold for a reproduction's results on its Test world, one per line."""
    n = _numbers(doc, spec)
    return [text for finding in _FINDINGS if (text := finding(n)) is not None]
