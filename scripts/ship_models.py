"""Make the models that come with the project from a full `rdlnav reproduce` folder.

For each of the paper's three controllers, the seed whose model has the lowest validation
error on the Train world's validation episodes is shipped (never chosen by Test-world
numbers), with the autoencoder it was trained on. Each gets a model card: its data, seed and
recipe, and its evaluation on the Test world beside the 5-seed mean.

Where the reproduction ran DAgger loops for the paper's method, its shipped model is instead
the model of the loop whose model (its best round on the Train world's validation) validated
best by the score that chose the rounds (`rdlnav.learning.dagger.val_score`; then the lower
seed), with a card that gives the rounds, the frames they added, and its runs on the Test and
generated worlds.

    .venv/bin/python scripts/ship_models.py reproduce/FOLDER [--out models/shipped]
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path
from typing import Any

from rdlnav.evaluation.dagger_stage import CHOSEN
from rdlnav.learning.dagger import OUT_OF_BAND_WEIGHT, val_score
from rdlnav.learning.kinds import KINDS, METHOD, PAPER_KINDS
from rdlnav.learning.registry import load_record

ROWS = {
    "falling": "falls",
    "too_near_wall": "too near to wall (steps)",
    "lost_trajectory": "lost trajectory",
    "too_far_wall": "too far from wall (steps)",
    "no_visible_trajectory": "no visible trajectory (steps)",
}


def _choose(doc: dict[str, Any], kind: str) -> dict[str, Any]:
    """The kind's model with the lowest validation MSE (Train world), ties to the lower seed."""
    models = [m for m in doc["models"] if m["controller"] == kind]
    return min(models, key=lambda m: (m["metrics"]["val_mse"], m["seed"]))


def _autoencoder_line(doc: dict[str, Any], kind: str) -> list[str]:
    """How the kind's frozen autoencoder was chosen, where the reproduction chose one."""
    choice = doc.get("autoencoder_choice")
    if not KINDS[kind].uses_encoder or not choice or len(choice["candidates"]) < 2:
        return []
    kept = next(c for c in choice["candidates"] if c["autoencoder_id"] == choice["chosen"])
    seeds = ", ".join(str(c["seed"]) for c in choice["candidates"])
    return [
        f"- Autoencoder (frozen): seed {kept['seed']} of the seeds {seeds}, the one whose "
        f"{len(kept['models'])} {KINDS[choice['controller']].label} models drove the Train "
        f"world best ({choice['val_steps']} steps from start pose "
        f"{', '.join(map(str, choice['val_starts']))}; the Test world played no part)."
    ]


def _card(doc: dict[str, Any], chosen: dict[str, Any]) -> str:
    kind, seed = chosen["controller"], chosen["seed"]
    runs = doc["controllers"][kind]["runs"]
    run = next(r for r in runs if r["model_id"] == chosen["model_id"])
    mean = doc["controllers"][kind]["mean"]["failures"]
    std = doc["controllers"][kind]["std"]["failures"]
    data, cfg, m = doc["data"], doc["config"], chosen["metrics"]
    what = KINDS[kind].help
    lines = [
        f"# {KINDS[kind].label} ({kind}), seed {seed}",
        "",
        f"{what[:1].upper()}{what[1:]}. Made by a full `rdlnav reproduce` and shipped by "
        "`scripts/ship_models.py`, which takes, of the 5 seeds, the one with the lowest "
        "validation error on the Train world's validation episodes (never by Test numbers).",
        "",
        f"- Data: {data['demo_frames']} frames in {data['demo_episodes']} episodes of the noisy "
        f"expert (noise {cfg['noise']}) on the {cfg['train_world']} world, and "
        f"{data['random_frames']} random-walk frames for the autoencoder.",
        f"- Training: {m['train_frames']} frames in {m['train_episodes']} episodes; validation "
        f"{m['val_frames']} frames in {m['val_episodes']} episodes: MSE {m['val_mse']:.1f} deg^2, "
        f"command accuracy {100 * m['val_command_accuracy']:.0f}%.",
        *_autoencoder_line(doc, kind),
        f"- Test world, one run of {run['steps']} control steps from start {run['start']}:",
        "",
        "| failure | this model | all 5 seeds (mean ± std) |",
        "|---|---|---|",
    ]
    for key, label in ROWS.items():
        lines.append(f"| {label} | {run['failures'][key]} | {mean[key]:.1f} ± {std[key]:.1f} |")
    return "\n".join(lines) + "\n"


_MODES = {
    "all": "plain DAgger: the model drives every step and the expert labels every frame",
    "gated": "gated: the expert takes over where the model is about to fail, and each takeover "
    "becomes an intervention episode",
}


def _best_loop(doc: dict[str, Any]) -> dict[str, Any] | None:
    """The method's DAgger loop whose model (its chosen round) validated best on the Train
    world, by the score that chose the rounds; the lowest seed of equals."""
    loops = [lp for lp in doc.get("dagger_loops", []) if lp["controller"] == METHOD]
    if not loops:
        return None

    def score(lp: dict[str, Any]) -> tuple[float, int]:
        return (val_score(lp["rounds"][lp["chosen"]]["val"]), lp["seed"])

    return min(loops, key=score)


def _dagger_card(doc: dict[str, Any], loop: dict[str, Any]) -> str:
    """The card of a DAgger model: how it was made, its rounds, and its runs."""
    chosen = loop["rounds"][loop["chosen"]]
    seed, model_id, n = loop["seed"], chosen["model_id"], loop["rounds"][-1]["round"]
    runs = doc["dagger_runs"][f"{METHOD}@{CHOSEN}"]
    cfg, data = doc["config"], doc["data"]
    lines = [
        f"# {KINDS[METHOD].label} ({METHOD}) after DAgger (round {chosen['round']}), seed {seed}",
        "",
        f"Made by a full `rdlnav reproduce`: the seed-{seed} {KINDS[METHOD].label} trained on "
        f"{data['demo_frames']} noisy-expert frames of the {cfg['train_world']} world, then "
        f"{n} round{'s' * (n > 1)} of DAgger there "
        f"({_MODES[cfg['dagger_mode']]}; {cfg['dagger_frames_per_round']} driven steps a round), "
        "each round trained again on the demonstrations and every frame the rounds added. "
        f"This is round {chosen['round']}'s model, the round of its loop that validated best "
        f"on the Train world (falls + lost trajectories + {OUT_OF_BAND_WEIGHT:g} x the share of "
        "steps outside the wall band). Shipped by `scripts/ship_models.py`: of the 5 seeds' "
        "loops, the one whose model validated best by the same score (never chosen by Test "
        "numbers).",
        *(["", *_autoencoder_line(doc, METHOD)] if _autoencoder_line(doc, METHOD) else []),
        "",
        "| round | frames added | takeover share | Train-world validation: falls, too far |",
        "|---|---|---|---|",
    ]
    for r in loop["rounds"]:
        share = "–" if r["takeover_share"] is None else f"{100 * r['takeover_share']:.0f}%"
        v = r["val"]
        val = f"{v['falling']} fall{'s' * (v['falling'] != 1)}, {v['too_far_wall']} steps"
        lines.append(f"| {r['round']} | {r['frames_added']} | {share} | {val} |")
    lines += [
        "",
        "Its runs on the Test world and the generated worlds (failures per run):",
        "",
    ]
    lines += ["| world | start | steps | " + " | ".join(ROWS.values()) + " |"]
    lines += ["|---|---|---|" + "---|" * len(ROWS)]
    for run in (r for r in runs if r["model_id"] == model_id):
        counts = " | ".join(str(run["failures"][k]) for k in ROWS)
        lines.append(f"| {run['world']} | {run['start']} | {run['steps']} | {counts} |")
    return "\n".join(lines) + "\n"


def _ship(src: Path, out: Path, card: str | None) -> None:
    target = out / src.name
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(src, target)
    meta = json.loads((target / "model.json").read_text())
    meta["shipped"], meta["card"] = True, card or ""
    (target / "model.json").write_text(json.dumps(meta, indent=2))


def main() -> None:
    """Ship the chosen models of a reproduction folder."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", type=Path, help="a full `rdlnav reproduce` output folder")
    p.add_argument("--out", type=Path, default=Path("models/shipped"))
    args = p.parse_args()
    doc = json.loads((args.folder / "results.json").read_text())
    models = args.folder / "models"
    args.out.mkdir(parents=True, exist_ok=True)
    for kind in PAPER_KINDS:
        chosen = _choose(doc, kind)
        loop = _best_loop(doc) if kind == METHOD else None
        if loop is not None:
            chosen = {"model_id": loop["rounds"][loop["chosen"]]["model_id"], "seed": loop["seed"]}
            _ship(models / chosen["model_id"], args.out, _dagger_card(doc, loop))
        else:
            _ship(models / chosen["model_id"], args.out, _card(doc, chosen))
        ae = load_record(chosen["model_id"], models).autoencoder_id
        if ae:
            _ship(models / ae, args.out, None)
        also = f" and {ae}" if ae else ""
        print(f"shipped {chosen['model_id']} (seed {chosen['seed']}){also}")


if __name__ == "__main__":
    main()
