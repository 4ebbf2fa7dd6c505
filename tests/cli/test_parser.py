"""The `rdlnav` parser: torch-free, every command wired, the exit codes of its failures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import rdlnav.cli.drive
from rdlnav._gl import GLUnavailableError
from rdlnav.cli import _build_parser, main
from rdlnav.learning.kinds import CONTROLLER_KINDS, KINDS

COMMANDS = ("run", "collect", "serve", "train", "export", "eval", "reproduce", "bench")


def test_building_and_parsing_loads_no_torch() -> None:
    code = (
        "import sys\n"
        "from rdlnav.cli import _build_parser\n"
        "p = _build_parser()\n"
        "p.parse_args(['run', '--driver', 'model:abc', '--steps', '5'])\n"
        "p.parse_args(['train', '--controller', 'rdl'])\n"
        "p.format_help()\n"
        "assert 'torch' not in sys.modules, 'the parser imported torch'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_help_lists_every_command(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert all(command in out for command in COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_runs_a_function(command: str) -> None:
    required = {
        "train": ["--controller", "rdl"],
        "export": ["--format", "hdf5", "--out", "x"],
        "eval": ["--model", "expert"],
    }
    args = _build_parser().parse_args([command, *required.get(command, [])])
    assert args.command == command and callable(args.func)


def test_train_offers_every_kind_with_its_help(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    for kind in CONTROLLER_KINDS:
        assert f"{kind}: {KINDS[kind].help}" in out
    for kind in CONTROLLER_KINDS:
        assert _build_parser().parse_args(["train", "--controller", kind]).controller == kind
    with pytest.raises(SystemExit) as exit_:
        main(["train", "--controller", "transformer"])
    assert exit_.value.code == 2


@pytest.mark.parametrize("text", ["keyboard", "model:", "human", ""])
def test_headless_drivers_are_expert_random_or_a_model(
    text: str, capsys: pytest.CaptureFixture
) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["run", "--driver", text])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "argument --driver" in err and "expert, random" in err and "model:" in err


@pytest.mark.parametrize("driver", ["expert", "random", "model:abc", "model:/some/folder"])
def test_driver_names_that_parse(driver: str) -> None:
    assert _build_parser().parse_args(["collect", "--driver", driver]).driver == driver


@pytest.mark.parametrize("flag", ["--steps", "--episode-steps"])
@pytest.mark.parametrize("value", ["0", "-3"])
def test_counts_must_be_positive(flag: str, value: str, capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["run", flag, value])
    assert exit_.value.code == 2
    assert f"must be a positive integer, got {value}" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("error", "code", "message"),
    [
        (GLUnavailableError("no EGL"), 1, "rdlnav: error: no EGL"),
        (KeyboardInterrupt(), 130, ""),
    ],
)
def test_failures_map_to_exit_codes(
    error: BaseException,
    code: int,
    message: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture,
) -> None:
    def fails(_: object) -> int:
        raise error

    monkeypatch.setattr(rdlnav.cli.drive, "_run", fails)
    assert main(["run"]) == code
    assert capsys.readouterr().err.strip() == message


def test_a_missing_world_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["run", "--world", str(tmp_path / "nowhere.toml"), "--steps", "1"]) == 2
    assert capsys.readouterr().err.startswith("rdlnav: error: ")


@pytest.mark.parametrize("seconds", ["0.1", "61", "nan", "inf", "soon"])
def test_a_deadman_out_of_range_is_refused_by_name(
    seconds: str, capsys: pytest.CaptureFixture
) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["serve", "--deadman-s", seconds])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "argument --deadman-s" in err and repr(seconds) in err and "0.5 to 60" in err


def test_the_deadman_defaults_to_a_second() -> None:
    assert _build_parser().parse_args(["serve"]).deadman_s == 1.0
    assert _build_parser().parse_args(["serve", "--deadman-s", "4"]).deadman_s == 4.0
