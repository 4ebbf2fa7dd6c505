"""The `rdlnav` command: the server, headless drives, data collection, training, evaluation,
the reproduction of Table I and benchmarks."""

from __future__ import annotations

import argparse
import json
import sys
import time

__all__ = ["main"]

EXIT_BAD_INPUT = 2
DB_HELP = "SQLite file or database URL (default RDLNAV_DATABASE_URL, else datasets/rdlnav.db)"


class _Progress:
    """Progress on stderr, at most every `every_s` seconds, so long runs show they live."""

    def __init__(self, label: str, total: int, every_s: float = 2.0) -> None:
        self.label, self.total, self.every_s = label, total, every_s
        self.t0 = self.last = time.monotonic()

    def update(self, done: int) -> None:
        now = time.monotonic()
        if now - self.last < self.every_s and done < self.total:
            return
        self.last = now
        rate = done / max(now - self.t0, 1e-9)
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        print(
            f"{self.label}: {done}/{self.total} steps ({100 * done / self.total:.0f}%), "
            f"{rate:.1f} steps/s, {eta:.0f} s left",
            file=sys.stderr,
            flush=True,
        )


def _controller(name: str, world, seed: int, noise: float, mode: str | None = None):  # noqa: ANN001, ANN202
    from rdlnav.control import ExpertCfg, ExpertController, RandomWalkController

    if name == "expert":
        return ExpertController(world, ExpertCfg(noise=noise), seed=seed)
    if name == "random":
        return RandomWalkController(seed=seed)
    from rdlnav.learning import load_controller
    from rdlnav.settings import get_settings

    return load_controller(name.removeprefix("model:"), get_settings().models_dir, mode=mode)


def _driver(text: str) -> str:
    if text in ("expert", "random") or (text.startswith("model:") and len(text) > 6):
        return text
    raise argparse.ArgumentTypeError(f"expected expert, random or model:ID|PATH, got {text!r}")


def _failure_table(failures: dict[str, int], steps: int) -> str:
    width = max(len(k) for k in failures)
    lines = [f"{'failure':<{width}}  {'count':>6}  {'per 100 steps':>13}"]
    for key, n in failures.items():
        lines.append(f"{key:<{width}}  {n:>6}  {100 * n / max(steps, 1):>13.1f}")
    return "\n".join(lines)


def _drive(args: argparse.Namespace, *, record: bool) -> int:
    from rdlnav.collect import drive_episodes
    from rdlnav.world import load_world

    world = load_world(args.world)
    recorder = None
    if record:
        from rdlnav.data import Recorder, make_engine, mark_interrupted
        from rdlnav.settings import get_settings

        db = args.db or get_settings().database_url or get_settings().default_db_path
        engine = make_engine(db)
        mark_interrupted(engine)
        recorder = Recorder(engine)
    progress = _Progress(args.command, args.steps)
    t0 = time.perf_counter()
    drive = drive_episodes(
        world,
        lambda k: _controller(
            args.driver, world, args.seed + k, args.noise, getattr(args, "mode", None)
        ),
        steps=args.steps,
        episode_steps=args.episode_steps,
        start=args.start,
        recorder=recorder,
        episode_info={
            "world": world.spec.name,
            "driver": args.driver,
            "operator": getattr(args, "operator", None),
            "tags": getattr(args, "tag", None) or [],
        },
        clean_labels=getattr(args, "label", "applied") == "clean" and args.driver == "expert",
        on_step=progress.update,
    )
    totals, episodes = drive.totals, drive.episodes
    wall_s = time.perf_counter() - t0
    out = totals.as_dict() | {"wall_s": round(wall_s, 3)}
    if record:
        summary = {"db": str(db), "episodes": episodes}
        print(
            f"recorded {sum(e['frames'] for e in episodes)} frames in {len(episodes)} "
            f"episode(s) into {db}"
        )
        print(json.dumps(summary) if args.json else _failure_table(out["failures"], out["steps"]))
        return 0
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"{out['steps']} steps, {out['distance_m']:.1f} m, {out['sim_s']:.0f} s simulated "
            f"in {wall_s:.1f} s ({out['sim_s'] / wall_s:.1f}x real time)"
        )
        print(_failure_table(out["failures"], out["steps"]))
    return 0


def _is_loopback(host: str) -> bool:
    import ipaddress

    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _serve(args: argparse.Namespace) -> int:
    import uvicorn

    from rdlnav.api import AppCfg, create_app
    from rdlnav.settings import get_settings
    from rdlnav.world import load_world_spec, resolve_world_path

    settings = get_settings()
    if not _is_loopback(args.host) and not settings.token:
        print(
            f"rdlnav: error: serving on {args.host} needs an access token: set RDLNAV_TOKEN "
            "(every request must then carry it), or serve on 127.0.0.1",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    load_world_spec(resolve_world_path(args.world, settings.worlds_dir))  # fail fast, exit 2
    db = args.db or settings.database_url or settings.default_db_path
    app = create_app(
        AppCfg(world=args.world, db=db, viser_port=args.viser_port, token=settings.token or None)
    )
    shown = "127.0.0.1" if args.host in ("0.0.0.0", "::") else args.host
    print(f"rdlnav: open http://{shown}:{args.port}/  (database {db})", flush=True)
    uvicorn.run(app, host=args.host, port=args.port, log_level="warning", ws_max_size=1 << 20)
    return 0


def _train(args: argparse.Namespace) -> int:
    from rdlnav.data import make_engine
    from rdlnav.jobs import train_cfg_from_params
    from rdlnav.learning import train
    from rdlnav.settings import get_settings

    settings = get_settings()
    db = args.db or settings.database_url or settings.default_db_path
    cfg = train_cfg_from_params(
        {
            "controller": args.controller,
            "episodes": args.episodes,
            "seed": args.seed,
            "autoencoder_id": args.autoencoder,
            "autoencoder_episodes": args.ae_episodes,
            "output_mode": args.mode or "continuous",
            "epochs": args.epochs,
            "autoencoder_epochs": args.ae_epochs,
        }
    )

    def progress(event: dict) -> None:
        if "log" in event:
            print(f"train: {event['log']}", file=sys.stderr, flush=True)
        elif "epoch" in event:
            val = f", val {event['val_loss']:.4g}" if event.get("val_loss") is not None else ""
            print(
                f"train: {event['phase']} epoch {event['epoch']}/{event['epochs']}: loss "
                f"{event['loss']:.4g}{val}",
                file=sys.stderr,
                flush=True,
            )

    record = train(cfg, engine=make_engine(db), models_dir=settings.models_dir, progress=progress)
    out = {
        "model_id": record.id,
        "controller": record.kind,
        "path": record.path,
        "metrics": record.metrics,
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(f"model {record.id} ({record.kind}) saved in {record.path}")
        for k, v in record.metrics.items():
            print(f"  {k:24} {v}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from pathlib import Path

    from rdlnav.data import make_engine
    from rdlnav.data.export import export_episodes
    from rdlnav.learning import parse_selector
    from rdlnav.learning.dataset import select_episode_ids
    from rdlnav.settings import get_settings

    settings = get_settings()
    engine = make_engine(args.db or settings.database_url or settings.default_db_path)
    ids = select_episode_ids(engine, parse_selector(args.episodes))
    try:
        result = export_episodes(engine, episode_ids=ids, fmt=args.format, out=Path(args.out))
    except FileExistsError as e:
        print(f"rdlnav: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(
        f"exported {result.episodes} episodes, {result.frames} frames ({result.format}) "
        f"to {result.path}"
    )
    if args.json:
        print(json.dumps(vars(result)))
    return 0


def _eval(args: argparse.Namespace) -> int:
    from pathlib import Path

    from rdlnav.evaluation import evaluate, public
    from rdlnav.evaluation.table import markdown_table, table_one
    from rdlnav.settings import get_settings

    settings = get_settings()

    def on_run(run: dict) -> None:
        f = run["failures"]
        print(
            f"eval: run {run['run']} (start {run['start']}): {run['steps']} steps, "
            f"{run['distance_m']:.0f} m, {run['pits_met']} pits met, falls {f['falling']}, "
            f"lost {f['lost_trajectory']}, "
            f"too near {f['too_near_wall']} in {run['wall_s']:.0f} s",
            file=sys.stderr,
            flush=True,
        )

    doc = evaluate(
        args.model,
        args.world,
        models_dir=settings.models_dir,
        worlds_dir=settings.worlds_dir,
        runs=args.runs,
        steps=args.steps,
        seed=args.seed,
        mode=args.mode,
        workers=args.workers,
        out_dir=Path(args.out) if args.out else None,
        group=args.group,
        on_run=on_run,
    )
    print(
        f"{doc['controller']} {doc['model']} on {doc['world']}: "
        f"{args.runs} runs x {args.steps} steps"
    )
    print(markdown_table(table_one({doc["controller"]: doc["runs"]})))
    print(f"results: {doc['path']}/results.json, figure: {doc['path']}/trajectories.png")
    if args.json:
        print(json.dumps(public(doc)))
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from datetime import datetime
    from pathlib import Path

    from rdlnav.evaluation.reproduce import FULL, QUICK, reproduce
    from rdlnav.settings import get_settings

    settings = get_settings()
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    out = (
        Path(args.out)
        if args.out
        else Path("reproduce") / (stamp + ("-quick" if args.quick else ""))
    )
    cfg = QUICK if args.quick else FULL
    if args.workers:
        from dataclasses import replace

        cfg = replace(cfg, workers=args.workers)
    try:
        doc = reproduce(
            cfg, out, worlds_dir=settings.worlds_dir, evaluations_dir=settings.evaluations_dir
        )
    except FileExistsError as e:
        print(f"rdlnav: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from rdlnav.evaluation.table import markdown_table

    print(markdown_table(doc["table"]))
    claim = doc["claim"]
    for c in claim["checks"]:
        print(f"{'yes' if c['holds'] else 'NO '}  {c['check']}: {c['detail']}")
    print(f"report: {out / 'REPORT.md'}  results: {out / 'results.json'}")
    if args.json:
        print(json.dumps({"out": str(out), "claim": claim, "timings_s": doc["timings_s"]}))
    return 0


def _bench(args: argparse.Namespace) -> int:
    from rdlnav.bench import run_benchmarks

    return run_benchmarks(
        world=args.world,
        steps=args.steps,
        as_json=args.json,
        learning_frames=args.learning_frames,
        soak_s=args.soak,
    )


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rdlnav", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp: argparse.ArgumentParser, steps: int) -> None:
        sp.add_argument(
            "--world",
            default="train",
            help="a world name in worlds/ (train, test) or a path to a world file",
        )
        sp.add_argument(
            "--driver",
            type=_driver,
            default="expert",
            help="expert, random, or model:ID|PATH (a trained model)",
        )
        sp.add_argument(
            "--mode",
            choices=("snap", "continuous"),
            default=None,
            help="models only: snap the output to the nearest command, or apply it "
            "as it is within [-20, +30] (default: the model's own setting)",
        )
        sp.add_argument("--steps", type=_positive_int, default=steps)
        sp.add_argument("--seed", type=int, default=0)
        sp.add_argument("--start", type=int, default=0, help="index of the first start pose")
        sp.add_argument(
            "--noise",
            type=float,
            default=0.0,
            help="expert only: human-like mistakes, 0 (none) to 1",
        )
        sp.add_argument(
            "--episode-steps",
            type=_positive_int,
            default=None,
            help="split the drive into episodes of this many steps",
        )
        sp.add_argument("--json", action="store_true", help="last line of stdout is JSON")

    run = sub.add_parser("run", help="drive headless and print the failure table")
    common(run, 1800)
    collect = sub.add_parser("collect", help="drive headless and record episodes into SQLite")
    common(collect, 600)
    collect.add_argument("--db", default=None, help=DB_HELP)
    collect.add_argument("--operator", default=None)
    collect.add_argument(
        "--label",
        choices=("applied", "clean"),
        default="applied",
        help="expert only: label frames with the command applied (mistakes "
        "included, like a person's), or with the clean expert's intention "
        "while the noise still steers the robot (recoveries, clean labels)",
    )
    collect.add_argument("--tag", action="append", help="a tag for the episodes (repeatable)")
    serve = sub.add_parser("serve", help="start the web app: 3D view, teleop, recording")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    serve.add_argument(
        "--world",
        default="train",
        help="a world name in worlds/ (train, test) or a path to a world file",
    )
    serve.add_argument("--db", default=None, help=DB_HELP)
    serve.add_argument(
        "--viser-port",
        type=int,
        default=0,
        help="loopback port of the internal 3D-view server (default: any free)",
    )
    tr = sub.add_parser("train", help="train a controller on recorded episodes")
    tr.add_argument(
        "--controller",
        # rdlnav.learning.kinds.CONTROLLER_KINDS, spelled out: importing it loads torch.
        choices=("sdl", "rdl", "mlp-lstm", "mlp", "rdl-grid"),
        required=True,
        help="ablations: mlp, the MLP-LSTM without its LSTM (no memory); rdl-grid, RDL "
        "without the autoencoder (the 96 grid values and 4 expert features into the Elman "
        "layer)",
    )
    tr.add_argument("--db", default=None, help=DB_HELP)
    tr.add_argument(
        "--episodes",
        default=None,
        help="episode selector, e.g. world=train,tag=demo,split=train (default all)",
    )
    tr.add_argument(
        "--ae-episodes",
        default=None,
        help="episodes whose depth grids train the autoencoder (default all)",
    )
    tr.add_argument("--autoencoder", default=None, help="reuse this autoencoder id")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument(
        "--epochs", type=_positive_int, default=None, help="override the controller's epochs"
    )
    tr.add_argument(
        "--ae-epochs", type=_positive_int, default=None, help="override the autoencoder's epochs"
    )
    tr.add_argument(
        "--mode",
        choices=("snap", "continuous"),
        default=None,
        help="how the model's output becomes a command when it drives",
    )
    tr.add_argument("--json", action="store_true", help="last line of stdout is JSON")
    ex = sub.add_parser("export", help="export episodes with their effective labels")
    ex.add_argument("--format", choices=("lerobot", "hdf5"), required=True)
    ex.add_argument("--db", default=None, help=DB_HELP)
    ex.add_argument("--episodes", default=None, help="episode selector (default all)")
    ex.add_argument("--out", required=True, help="an empty or new folder")
    ex.add_argument("--json", action="store_true", help="last line of stdout is JSON")
    ev = sub.add_parser("eval", help="evaluate a controller: N runs, Table I counts, figure")
    ev.add_argument("--model", required=True, help="expert, a model id, or a model folder")
    ev.add_argument(
        "--world",
        default="test",
        help="a world name in worlds/ (train, test) or a path to a world file",
    )
    ev.add_argument("--runs", type=_positive_int, default=5)
    ev.add_argument("--steps", type=_positive_int, default=1800)
    ev.add_argument("--seed", type=int, default=0, help="run i starts at start pose seed+i")
    ev.add_argument("--mode", choices=("snap", "continuous"), default=None)
    ev.add_argument(
        "--workers", type=_positive_int, default=None, help="parallel runs (default: one per core)"
    )
    ev.add_argument("--out", default=None, help="folder for results.json and trajectories.png")
    ev.add_argument("--group", default=None, help="a label to compare evaluations by")
    ev.add_argument("--json", action="store_true", help="last line of stdout is JSON")
    rp = sub.add_parser(
        "reproduce",
        help="the paper's experiment end to end: data, 5 seeds x 3 controllers, Table I",
    )
    rp.add_argument("--quick", action="store_true", help="a small version (minutes, for CI)")
    rp.add_argument("--out", default=None, help="a new folder (default reproduce/<time>)")
    rp.add_argument("--workers", type=_positive_int, default=None, help="default: one per core")
    rp.add_argument("--json", action="store_true", help="last line of stdout is JSON")
    bench = sub.add_parser("bench", help="measure simulation, rendering and recording speed")
    bench.add_argument("--world", default="train")
    bench.add_argument("--steps", type=_positive_int, default=150)
    bench.add_argument(
        "--learning-frames",
        type=int,
        default=5640,
        help="noisy-expert frames for the training benchmark (0 skips it)",
    )
    bench.add_argument(
        "--soak",
        type=float,
        default=0,
        metavar="SECONDS",
        help="instead: 10 watching tabs and a driver for SECONDS (RELIABILITY.md uses 300)",
    )
    bench.add_argument("--json", action="store_true")
    return p


def _positive_int(text: str) -> int:
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `rdlnav` console script."""
    args = _parser().parse_args(argv)
    from rdlnav._gl import GLUnavailableError
    from rdlnav.evaluation import EvalError
    from rdlnav.learning import DatasetError, ModelError
    from rdlnav.world import WorldFileError

    try:
        if args.command == "run":
            return _drive(args, record=False)
        if args.command == "collect":
            return _drive(args, record=True)
        if args.command == "serve":
            return _serve(args)
        if args.command == "train":
            return _train(args)
        if args.command == "export":
            return _export(args)
        if args.command == "eval":
            return _eval(args)
        if args.command == "reproduce":
            return _reproduce(args)
        return _bench(args)
    except WorldFileError as e:
        print(f"rdlnav: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (ModelError, DatasetError, EvalError) as e:
        print(f"rdlnav: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except GLUnavailableError as e:
        print(f"rdlnav: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
