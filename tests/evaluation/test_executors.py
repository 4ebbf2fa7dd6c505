"""The worker pools: each spawned worker renders in its own thread, unless the user chose."""

from __future__ import annotations

import os

import pytest

from rdlnav.evaluation.executors import process_pool


def _lp_threads() -> str | None:
    return os.environ.get("LP_NUM_THREADS")


def test_a_pool_worker_renders_in_its_own_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("LP_NUM_THREADS", raising=False)
    with process_pool(1) as pool:
        assert pool.submit(_lp_threads).result() == "0"
    assert "LP_NUM_THREADS" not in os.environ, "the parent's environment is left alone"


def test_the_users_renderer_threads_are_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("LP_NUM_THREADS", "3")
    with process_pool(1) as pool:
        assert pool.submit(_lp_threads).result() == "3"
