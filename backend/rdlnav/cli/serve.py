"""`rdlnav serve`: the web app with its 3D view, teleop and recording."""

from __future__ import annotations

import argparse
import ipaddress
from typing import TYPE_CHECKING, Any

from rdlnav.cli.args import add_db, add_world, database, fail
from rdlnav.settings import DEADMAN_MAX_S, DEADMAN_MIN_S, DEADMAN_S

if TYPE_CHECKING:
    from rdlnav.settings import Settings

__all__ = ["LOG_FORMAT", "log_config", "register"]

LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `serve` command."""
    serve = sub.add_parser("serve", help="start the web app: 3D view, teleop, recording")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    add_world(serve)
    add_db(serve)
    serve.add_argument(
        "--viser-port",
        type=int,
        default=0,
        help="loopback port of the internal 3D-view server (default: any free)",
    )
    serve.add_argument(
        "--deadman-s",
        type=_deadman_seconds,
        default=DEADMAN_S,
        metavar="S",
        help=f"seconds the driving tab may be silent before keyboard driving stops (default "
        f"{DEADMAN_S:g}; its heartbeat comes every 0.25 s: raise this for a slow link)",
    )
    serve.set_defaults(func=_serve)


def _deadman_seconds(text: str) -> float:
    try:
        seconds = float(text)
    except ValueError:
        seconds = float("nan")
    if not DEADMAN_MIN_S <= seconds <= DEADMAN_MAX_S:  # also refuses nan
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a number of seconds from {DEADMAN_MIN_S:g} to {DEADMAN_MAX_S:g}"
        )
    return seconds


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _allowed_hosts(host: str, settings: Settings) -> tuple[str, ...]:
    """The host names besides loopback that browsers may use: the configured ones, the one
    served on, and on every interface with a token (which guards it) any name."""
    names = settings.allowed_host_names
    if names:
        return names
    if host in ("0.0.0.0", "::"):
        return ("*",)
    return () if _is_loopback(host) else (host,)


def log_config(level: str = "INFO") -> dict[str, Any]:
    """The server's logging: time, level and logger name on every line of the app's loggers
    and of uvicorn's, its access log included, to stderr."""
    handler = {"class": "logging.StreamHandler", "formatter": "plain", "stream": "ext://sys.stderr"}
    quiet = {"handlers": ["stderr"], "level": level, "propagate": False}
    return {
        "version": 1,
        "disable_existing_loggers": False,
        "formatters": {"plain": {"format": LOG_FORMAT}},
        "handlers": {"stderr": handler},
        "loggers": {name: quiet for name in ("rdlnav", "uvicorn", "uvicorn.access")},
    }


def _serve(args: argparse.Namespace) -> int:
    import uvicorn

    from rdlnav.api import AppCfg, create_app
    from rdlnav.api.ws import MAX_FRAME_BYTES
    from rdlnav.settings import get_settings
    from rdlnav.world import load_world_spec, resolve_world_path

    settings = get_settings()
    if not _is_loopback(args.host) and not settings.token:
        return fail(
            f"serving on {args.host} needs an access token: set RDLNAV_TOKEN "
            "(every request must then carry it), or serve on 127.0.0.1"
        )
    load_world_spec(resolve_world_path(args.world, settings.worlds_dir))  # fail fast, exit 2
    db = database(args)
    app = create_app(
        AppCfg(
            world=args.world,
            db=db,
            viser_port=args.viser_port,
            token=settings.token or None,
            allowed_hosts=_allowed_hosts(args.host, settings),
            shipped_dir=settings.shipped_models_dir,
            reference_dir=settings.reference_dir,
            deadman_s=args.deadman_s,
        )
    )
    shown = "127.0.0.1" if args.host in ("0.0.0.0", "::") else args.host
    print(f"rdlnav: open http://{shown}:{args.port}/  (database {db})", flush=True)
    uvicorn.run(
        app,
        host=args.host,
        port=args.port,
        log_config=log_config(),
        access_log=True,
        ws_max_size=MAX_FRAME_BYTES,
        # Open WebSockets and streams (job events) end within this on SIGTERM or Ctrl-C.
        timeout_graceful_shutdown=5,
    )
    return 0
