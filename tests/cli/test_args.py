"""The shared arguments: which database a command uses."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from pathlib import Path

import pytest

from rdlnav.cli.args import database
from rdlnav.settings import get_settings


@pytest.fixture
def fresh_settings(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[None]:
    monkeypatch.delenv("RDLNAV_DATABASE_URL", raising=False)
    monkeypatch.setenv("RDLNAV_DATASETS_DIR", str(tmp_path / "datasets"))
    get_settings.cache_clear()
    yield
    get_settings.cache_clear()


def test_db_flag_wins(fresh_settings: None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RDLNAV_DATABASE_URL", "sqlite:///env.db")
    get_settings.cache_clear()
    assert database(argparse.Namespace(db="flag.db")) == "flag.db"


def test_then_the_environment(fresh_settings: None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RDLNAV_DATABASE_URL", "sqlite:///env.db")
    get_settings.cache_clear()
    assert database(argparse.Namespace(db=None)) == "sqlite:///env.db"


def test_else_the_datasets_file(fresh_settings: None, tmp_path: Path) -> None:
    assert database(argparse.Namespace(db=None)) == tmp_path / "datasets" / "rdlnav.db"
