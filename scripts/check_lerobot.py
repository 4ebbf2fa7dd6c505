"""Check that an `rdlnav export --format lerobot` dataset loads in the released lerobot.

Three steps, run by `make check-lerobot`:

    python scripts/check_lerobot.py edit DB              # project venv: relabel and exclude
    python scripts/check_lerobot.py expected DB OUT.json # project venv: every kept frame
    LEROBOT_PY scripts/check_lerobot.py verify DIR OUT.json   # lerobot's venv (no rdlnav)

`expected` reads the database (effective labels, poses, images) and writes what each exported
frame must hold; `verify` loads DIR with `LeRobotDataset`, reads every frame and compares
action, state, indices, image shapes, the colour means and the depth millimetres (a hash of
the decoded uint16 image), and checks the stats against lerobot's own aggregation.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

# (episode position, kind, start, end, value): a relabel and an exclusion on two episodes.
EDITS = (
    (0, "command", 0, 4, {"command": -20.0}),
    (0, "exclude", 10, 14, {}),
    (1, "command", 20, 29, {"command": 30.0}),
    (1, "exclude", 0, 2, {}),
)
RGB_MEAN_TOLERANCE = 0.5 / 255  # JPEG decoders may differ by a level on a few pixels


def _depth_hash(depth_mm: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(depth_mm, "<u2").tobytes()).hexdigest()


def edit(db: str) -> None:
    """Relabel and exclude a few frames of the first two episodes."""
    from sqlmodel import Session

    from rdlnav.control import COMMANDS
    from rdlnav.data import make_engine
    from rdlnav.data.labels import add_edit
    from rdlnav.data.tables import Episode
    from rdlnav.learning import parse_selector
    from rdlnav.learning.dataset import select_episode_ids

    engine = make_engine(db)
    ids = select_episode_ids(engine, parse_selector(None))
    with Session(engine) as s:
        for pos, kind, start, end, value in EDITS:
            ep = s.get(Episode, ids[pos])
            add_edit(
                s,
                episode_id=ep.id,
                kind=kind,
                start=start,
                end=end,
                value=value,
                author="check-lerobot",
                frames=ep.frames,
                commands=COMMANDS.values,
            )
    print(f"edited episodes {ids[0]} and {ids[1]}: {len(EDITS)} edits")


def expected(db: str, out: str) -> None:
    """Write every kept frame's action, state and image digest, from the database."""
    import cv2
    from sqlmodel import Session, select

    from rdlnav.data import make_engine
    from rdlnav.data.labels import effective
    from rdlnav.data.tables import Episode, Frame
    from rdlnav.learning import parse_selector
    from rdlnav.learning.dataset import select_episode_ids

    engine = make_engine(db)
    episodes, relabelled, excluded = [], 0, 0
    with Session(engine) as s:
        for ep_id in select_episode_ids(engine, parse_selector(None)):
            labels = effective(s, ep_id)
            relabelled += int(np.sum(labels.included & (labels.command != labels.recorded)))
            excluded += int(np.sum(~labels.included))
            command = dict(zip(labels.index.tolist(), labels.command.tolist(), strict=True))
            kept = set(labels.index[labels.included].tolist())
            frames = []
            rows = s.exec(select(Frame).where(Frame.episode_id == ep_id).order_by(Frame.index))
            for f in rows.all():
                if f.index not in kept:
                    continue
                bgr = cv2.imdecode(np.frombuffer(f.color, np.uint8), cv2.IMREAD_COLOR)
                depth = cv2.imdecode(np.frombuffer(f.depth_png, np.uint8), cv2.IMREAD_UNCHANGED)
                frames.append(
                    {
                        "source_frame_index": f.index,
                        "action": command[f.index],
                        "state": [f.x, f.y, f.yaw_deg, f.roll_deg, f.pitch_deg],
                        "rgb_shape": list(bgr.shape),
                        "rgb_mean": (bgr[..., ::-1].reshape(-1, 3).mean(axis=0) / 255).tolist(),
                        "depth_shape": list(depth.shape),
                        "depth_sha256": _depth_hash(depth),
                    }
                )
            if frames:
                period = s.get(Episode, ep_id).control_period_s
                episodes.append({"source_episode_id": ep_id, "fps": 1 / period, "frames": frames})
    doc = {"episodes": episodes, "relabelled": relabelled, "excluded": excluded}
    Path(out).write_text(json.dumps(doc))
    total = sum(len(e["frames"]) for e in episodes)
    print(
        f"expected: {len(episodes)} episodes, {total} frames, {relabelled} relabelled, "
        f"{excluded} excluded"
    )


def _check_frame(item: dict, want: dict, where: str, fps: float, i: int) -> list[str]:
    import torch

    errors = []
    action = float(item["action"])
    if action != np.float32(want["action"]):
        errors.append(f"{where}: action {action} != {want['action']}")
    state = item["observation.state"].numpy()
    if not np.array_equal(state, np.float32(want["state"])):
        errors.append(f"{where}: state {state.tolist()} != {want['state']}")
    if int(item["source_frame_index"]) != want["source_frame_index"]:
        errors.append(f"{where}: source_frame_index {int(item['source_frame_index'])}")
    if int(item["frame_index"]) != i or abs(float(item["timestamp"]) - i / fps) > 1e-4:
        errors.append(f"{where}: frame_index/timestamp {int(item['frame_index'])}")
    h, w, c = want["rgb_shape"]
    image = item["observation.images.rgb"]
    if tuple(image.shape) != (c, h, w) or image.dtype != torch.float32:
        errors.append(f"{where}: rgb {tuple(image.shape)} {image.dtype}, want {(c, h, w)}")
    elif np.abs(image.mean(dim=(1, 2)).numpy() - want["rgb_mean"]).max() > RGB_MEAN_TOLERANCE:
        errors.append(f"{where}: rgb means {image.mean(dim=(1, 2)).tolist()}")
    depth = item["observation.depth"]
    if tuple(depth.shape) != (1, *want["depth_shape"]):
        errors.append(f"{where}: depth {tuple(depth.shape)}, want {want['depth_shape']}")
    elif _depth_hash((depth.to(torch.int32) & 0xFFFF).numpy()[0]) != want["depth_sha256"]:
        errors.append(f"{where}: depth millimetres differ from the recorded PNG")
    return errors


def _check_stats(ds: object) -> list[str]:
    """The per-episode stats aggregate, with lerobot's own code, to meta/stats.json."""
    from lerobot.datasets.compute_stats import aggregate_stats
    from lerobot.datasets.utils import load_nested_dataset, unflatten_dict

    episodes = load_nested_dataset(Path(ds.root) / "meta" / "episodes")
    per_episode = []
    for row in episodes:
        flat = {
            k.removeprefix("stats/"): np.array(v) for k, v in row.items() if k.startswith("stats/")
        }
        per_episode.append(unflatten_dict(flat))
    try:
        total = aggregate_stats(per_episode)
    except ValueError as e:
        return [f"lerobot refuses the episode stats: {e}"]
    errors = []
    for key, stats in total.items():
        for name, value in stats.items():
            if not np.allclose(value, ds.meta.stats[key][name], rtol=1e-6, atol=1e-9):
                errors.append(f"stats {key}/{name}: meta/stats.json differs from the episodes'")
    return errors


def verify(root: str, expected_path: str) -> int:
    """Load the export with LeRobotDataset and compare every frame; 0 when all agree."""
    import lerobot
    import torch
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    want = json.loads(Path(expected_path).read_text())
    t0 = time.perf_counter()
    ds = LeRobotDataset("local/rdlnav-check", root=root)
    loaded = time.perf_counter() - t0
    frames = [f for e in want["episodes"] for f in e["frames"]]
    errors = [] if len(ds) == len(frames) else [f"{len(ds)} frames, want {len(frames)}"]
    if ds.num_episodes != len(want["episodes"]):
        errors.append(f"{ds.num_episodes} episodes, want {len(want['episodes'])}")
    idx = 0
    for n, ep in enumerate(want["episodes"]):
        for i, frame in enumerate(ep["frames"]):
            item = ds[idx]
            where = f"episode {n} (source {ep['source_episode_id']}) frame {i}"
            if int(item["episode_index"]) != n or int(item["index"]) != idx:
                errors.append(f"{where}: episode_index/index {int(item['episode_index'])}")
            errors += _check_frame(item, frame, where, ep["fps"], i)
            if bool(item["next.done"]) != (i == len(ep["frames"]) - 1) or not item["task"]:
                errors.append(f"{where}: next.done or task")
            idx += 1
    batch = next(iter(torch.utils.data.DataLoader(ds, batch_size=8)))
    if tuple(batch["observation.images.rgb"].shape[:2]) != (8, 3):
        errors.append(f"DataLoader batch: rgb {tuple(batch['observation.images.rgb'].shape)}")
    errors += _check_stats(ds)
    took = time.perf_counter() - t0
    for e in errors[:20]:
        print("MISMATCH", e)
    print(
        f"lerobot {lerobot.__version__} (torch {torch.__version__}): loaded {root} in "
        f"{loaded:.1f} s; {len(ds)} frames of {ds.num_episodes} episodes read and compared in "
        f"{took:.1f} s; {want['relabelled']} relabelled and {want['excluded']} excluded frames "
        f"in the source; {len(errors)} mismatches"
    )
    return 1 if errors else 0


def main() -> int:
    """Run one step: edit, expected or verify."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="step", required=True)
    sub.add_parser("edit").add_argument("db")
    ex = sub.add_parser("expected")
    ex.add_argument("db")
    ex.add_argument("out")
    ve = sub.add_parser("verify")
    ve.add_argument("root")
    ve.add_argument("expected")
    args = p.parse_args()
    if args.step == "edit":
        edit(args.db)
    elif args.step == "expected":
        expected(args.db, args.out)
    else:
        return verify(args.root, args.expected)
    return 0


if __name__ == "__main__":
    sys.exit(main())
