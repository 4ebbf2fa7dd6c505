"""Who hears each publish of the live session: callbacks run on the simulation thread."""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

__all__ = ["Listeners"]

log = logging.getLogger(__name__)

Listener = Callable[[], None]


class Listeners:
    """Callbacks to call after each publish. One that raises is logged and stops nothing; once
    a remover returns, its listener is never called again (not even by a call already under
    way, which the remover waits for)."""

    def __init__(self) -> None:
        self._all: list[Listener] = []
        self._lock = threading.RLock()  # reentrant: a listener may remove itself

    def add(self, listener: Listener) -> Callable[[], None]:
        """Add `listener`; returns its remover."""
        with self._lock:
            self._all = [*self._all, listener]

        def remove() -> None:
            with self._lock:
                self._all = [f for f in self._all if f is not listener]

        return remove

    def call_all(self) -> None:
        """Call each listener in the order added."""
        with self._lock:
            for listener in self._all:
                if listener not in self._all:
                    continue  # removed by an earlier listener of this call
                try:
                    listener()
                except Exception:  # noqa: BLE001 (a listener must not stop the simulation)
                    log.exception("publish listener failed")
