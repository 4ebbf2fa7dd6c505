"""Publish listeners: called in order, one that fails stops none, and a removed one (even
removed during a call) is not called again."""

from __future__ import annotations

import logging

import pytest

from rdlnav.live.listeners import Listeners


def test_a_failing_listener_is_logged_and_the_others_still_hear(
    caplog: pytest.LogCaptureFixture,
) -> None:
    heard: list[str] = []
    listeners = Listeners()

    def fail() -> None:
        raise RuntimeError("a listener's own bug")

    listeners.add(lambda: heard.append("a"))
    listeners.add(fail)
    listeners.add(lambda: heard.append("c"))
    with caplog.at_level(logging.ERROR):
        listeners.call_all()
    assert heard == ["a", "c"] and "publish listener failed" in caplog.text


def test_a_listener_removed_during_a_call_is_not_called_again() -> None:
    heard: list[str] = []
    listeners = Listeners()
    removers: dict[str, object] = {}

    def once() -> None:
        heard.append("once")
        removers["once"]()  # removes itself

    def first() -> None:
        heard.append("first")
        removers["later"]()  # removes a listener that comes after it in this same call

    removers["first"] = listeners.add(first)
    removers["once"] = listeners.add(once)
    removers["later"] = listeners.add(lambda: heard.append("later"))
    listeners.call_all()
    listeners.call_all()
    assert heard == ["first", "once", "first"]
