"""The error a live-session command fails with."""

from __future__ import annotations

__all__ = ["SessionError"]


class SessionError(RuntimeError):
    """A command that cannot be carried out; the message says why."""
