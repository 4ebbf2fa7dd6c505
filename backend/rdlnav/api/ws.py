"""The teleop WebSocket: live state to every tab, keys and actions from the driving tab.

Protocol (JSON text frames; the README documents it for users):
client -> server
  {"type": "key", "key": "left"|"right", "down": true|false}
  {"type": "action", "action": "start"|"pause"|"reset"|"next_start"|"record"|"discard",
   "operator"?: str, "notes"?: str, "tags"?: [str], "confirm"?: true}
  {"type": "seat", "take": true|false}
  {"type": "ping", "t": number}                       (also the dead-man heartbeat)
server -> client
  {"type": "hello", "client": id, "seat": bool}
  {"type": "state", ...GET /api/state..., "seat": bool, "seat_holder": id|null, "tabs": n,
   "replay": {"episode_id", "frame", "frames", "t_s", "seconds", "speed_mps"}|null}
  {"type": "frame", "rgb": base64 JPEG, "depth": base64 JPEG, "cells": 6x8 bools}
  {"type": "pong", "t": number}
  {"type": "ok", "action": ..., "result": ...} | {"type": "error", "error": str}

A tab gets the state and the camera frame as soon as it connects, then each new state the
simulation publishes and each new frame; replies come before the state that shows their effect.
A message that is malformed, has a number that is not finite, or is over MAX_MESSAGE_BYTES gets
an error reply naming what is wrong, and the connection stays open. Only a message over
MAX_FRAME_BYTES, the server's own limit (`rdlnav serve` hands it to uvicorn), closes the
connection, with 1009.
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import itertools
import json
import logging
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

from fastapi import WebSocket, WebSocketDisconnect
from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from rdlnav.api.schemas import Tags
from rdlnav.data import StorageError
from rdlnav.live import CameraFrame, LiveSession, SessionError
from rdlnav.live import commands as cmd
from rdlnav.settings import DEADMAN_S
from rdlnav.world import WorldFileError

__all__ = ["MAX_FRAME_BYTES", "MAX_MESSAGE_BYTES", "ClientHub"]

log = logging.getLogger(__name__)
MAX_MESSAGE_BYTES = 16_384  # the largest message the page sends is an action with notes
MAX_FRAME_BYTES = 4 << 20  # a larger one is not even read: it closes the connection
_MAX_REPLIES = 32  # replies a tab may leave unread before the oldest are dropped


class _Msg(BaseModel):
    # NaN and infinity are not JSON: a number the server would echo must be finite.
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class KeyMsg(_Msg):
    type: Literal["key"]
    key: Literal["left", "right"]
    down: bool


class ActionMsg(_Msg):
    type: Literal["action"]
    action: Literal["start", "pause", "reset", "next_start", "record", "discard"]
    operator: str | None = Field(default=None, max_length=100)
    notes: str = Field(default="", max_length=10_000)
    tags: Tags = Field(default_factory=list)
    confirm: bool = False


class SeatMsg(_Msg):
    type: Literal["seat"]
    take: bool


class PingMsg(_Msg):
    type: Literal["ping"]
    t: float | None = None


ClientMsg = TypeAdapter(
    Annotated[KeyMsg | ActionMsg | SeatMsg | PingMsg, Field(discriminator="type")]
)


def _explain(err: ValidationError) -> str:
    parts = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"])
        parts.append(f"{loc}: {e['msg']}" if loc else e["msg"])
    return "; ".join(parts)


@dataclass(kw_only=True)
class _Client:
    """One tab: the replies it is owed, and the newest state and camera frame not yet sent.

    State and frame are slots, not a queue: a tab that reads slowly skips to the newest of each
    and never loses the picture, and a tab that connects gets both at once.
    """

    id: int
    ws: WebSocket
    replies: deque[str] = field(default_factory=lambda: deque(maxlen=_MAX_REPLIES))
    state: str | None = None
    frame: str | None = None
    state_version: int = -1  # the hub's state this tab has been handed last
    frame_version: int = -1  # the camera frame this tab has been handed last
    wake: asyncio.Event = field(default_factory=asyncio.Event)
    last_seen: float = field(default_factory=time.monotonic)

    def reply(self, text: str) -> None:
        """Queue a reply (the oldest goes if the tab has not read the last few)."""
        self.replies.append(text)
        self.wake.set()

    def offer(self, state: tuple[int, str], frame: tuple[int, str] | None) -> None:
        """Hand the tab the hub's newest state and camera frame, where it has not had them."""
        if state[0] != self.state_version:
            self.state_version, self.state = state
        if frame is not None and frame[0] != self.frame_version:
            self.frame_version, self.frame = frame
        if self.state is not None or self.frame is not None:
            self.wake.set()

    def take(self) -> list[str]:
        """What is due to be sent now: the replies, then the state and the frame."""
        due = [*self.replies, *(m for m in (self.state, self.frame) if m is not None)]
        self.state = self.frame = None
        self.replies.clear()
        return due


class ClientHub:
    """All connected tabs, the driving seat, the broadcast loop and the dead-man watch.

    The broadcast wakes whenever the live session publishes a new state (every simulation tick,
    and at once after a command such as a key), so a key's effect reaches the tabs as soon as
    the simulation shows it; `check_hz` is how often the dead-man is checked regardless.
    """

    def __init__(
        self, live: LiveSession, *, check_hz: float = 30.0, deadman_s: float = DEADMAN_S
    ) -> None:
        self.live = live
        self.check_hz, self.deadman_s = check_hz, deadman_s
        self.clients: dict[int, _Client] = {}
        self.seat: int | None = None
        self._ids = itertools.count(1)
        self._task: asyncio.Task | None = None
        self._deadman_fired = False
        self._published = asyncio.Event()
        self._unsubscribe: Callable[[], None] | None = None
        self._state: dict[str, Any] = {}  # the last state handed to the tabs, and its texts
        self._state_msg: tuple[int, dict[bool, str]] = (0, {})
        self._frame_msg: tuple[int, str] | None = None

    # -- lifecycle -----------------------------------------------------------------------------

    def start(self) -> None:
        loop = asyncio.get_running_loop()
        self._unsubscribe = self.live.on_publish(
            lambda: loop.call_soon_threadsafe(self._published.set)
        )
        self._task = loop.create_task(self._broadcast())

    async def stop(self) -> None:
        if self._unsubscribe is not None:
            self._unsubscribe()
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
        for client in list(self.clients.values()):
            with contextlib.suppress(Exception):
                await client.ws.close(1001)

    # -- one connection ------------------------------------------------------------------------

    async def serve(self, ws: WebSocket) -> None:
        await ws.accept()
        client = _Client(id=next(self._ids), ws=ws)
        self.clients[client.id] = client
        if self.seat is None:
            self._give_seat(client.id)
        hello = {"type": "hello", "client": client.id, "seat": self.seat == client.id}
        sender = asyncio.create_task(self._send_loop(client, json.dumps(hello)))
        self._hand_out()  # the state and the camera frame now, even while nothing moves
        try:
            while True:
                message = await ws.receive()
                if message["type"] == "websocket.disconnect":
                    break
                client.last_seen = time.monotonic()
                if client.id == self.seat:
                    self._deadman_fired = False
                reply = await self._handle(client, message)
                if reply is not None:
                    self._hand_out()  # so that the state sent after a reply shows its effect
                    client.reply(json.dumps(reply))
        except WebSocketDisconnect:
            pass
        finally:
            sender.cancel()
            self.clients.pop(client.id, None)
            if self.seat == client.id:
                self.seat = None
                self.live.submit(cmd.DeadMan())
            self._hand_out()

    async def _send_loop(self, client: _Client, hello: str) -> None:
        with contextlib.suppress(Exception):
            await client.ws.send_text(hello)
            while True:
                await client.wake.wait()
                client.wake.clear()
                for text in client.take():
                    await client.ws.send_text(text)

    def _give_seat(self, client_id: int | None) -> None:
        self.seat = client_id
        self._deadman_fired = False
        self._hand_out()

    # -- messages ------------------------------------------------------------------------------

    async def _handle(self, client: _Client, message: dict[str, Any]) -> dict[str, Any] | None:
        text = message.get("text")
        if text is None:
            return {"type": "error", "error": "send JSON text frames, not binary"}
        if len(text) > MAX_MESSAGE_BYTES:
            return {
                "type": "error",
                "error": f"message too large ({len(text)} bytes; the limit is {MAX_MESSAGE_BYTES})",
            }
        try:
            msg = ClientMsg.validate_json(text)
        except ValidationError as e:
            return {"type": "error", "error": f"invalid message: {_explain(e)}"}
        if isinstance(msg, PingMsg):
            return {"type": "pong", "t": msg.t}
        if isinstance(msg, SeatMsg):
            if msg.take:
                self._give_seat(client.id)
            elif self.seat == client.id:
                self._give_seat(None)
                self.live.submit(cmd.DeadMan())
            return {"type": "ok", "action": "seat", "result": self.seat == client.id}
        if self.seat != client.id:
            return {
                "type": "error",
                "error": "this tab is watching; take the driving seat to drive",
            }
        if isinstance(msg, KeyMsg):
            self.live.submit(cmd.Key(key=msg.key, down=msg.down))
            return None
        return await self._action(msg)

    async def _action(self, msg: ActionMsg) -> dict[str, Any]:
        if msg.action == "record":
            recording = self.live.state.get("recording") is not None
            command: cmd.Command = (
                cmd.StopRecording()
                if recording
                else cmd.StartRecording(operator=msg.operator, notes=msg.notes, tags=msg.tags)
            )
        elif msg.action == "discard":
            if not msg.confirm:
                return {"type": "error", "error": 'discard needs "confirm": true'}
            command = cmd.DiscardRecording()
        else:
            command = cmd.Action(kind=msg.action)
        self.live.submit(command)
        try:
            result = await asyncio.wait_for(asyncio.wrap_future(command.reply), 30)
        except (SessionError, StorageError, WorldFileError, ValueError, TimeoutError) as e:
            return {"type": "error", "error": str(e) or "the simulation did not answer"}
        return {"type": "ok", "action": msg.action, "result": result}

    # -- broadcast -----------------------------------------------------------------------------

    async def _broadcast(self) -> None:
        period = 1.0 / self.check_hz
        while True:
            # Not wait_for: on Python 3.11 it swallows a cancel that comes as the event is set
            # (each tick sets it), and stop() would then wait for this loop forever.
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(period):
                    await self._published.wait()
            self._published.clear()
            try:
                self._watch_deadman()
                self._hand_out()
            except Exception:  # the broadcast must outlive any one bad tick
                log.exception("broadcast failed")

    def _hand_out(self) -> None:
        """Offer every tab the newest state and camera frame (each tab takes what is new)."""
        if not self.live.state:
            return  # nothing published yet
        state = dict(self.live.state)
        state.update(type="state", seat_holder=self.seat, tabs=len(self.clients))
        if state != self._state:
            self._state = state
            texts = {seat: json.dumps(state | {"seat": seat}) for seat in (True, False)}
            self._state_msg = (self._state_msg[0] + 1, texts)
        frame = self.live.frame
        if frame is not None and (self._frame_msg is None or self._frame_msg[0] != frame.version):
            self._frame_msg = (frame.version, json.dumps(_frame_payload(frame)))
        version, texts = self._state_msg
        for client in self.clients.values():
            client.offer((version, texts[client.id == self.seat]), self._frame_msg)

    def _watch_deadman(self) -> None:
        holder = self.clients.get(self.seat) if self.seat is not None else None
        if holder is None or self._deadman_fired:
            return
        silent = time.monotonic() - holder.last_seen
        if silent > self.deadman_s:
            log.warning(
                "driving tab %d silent for %.1f s: stopping keyboard driving", holder.id, silent
            )
            self._deadman_fired = True
            self.live.submit(cmd.DeadMan())


def _frame_payload(frame: CameraFrame) -> dict[str, Any]:
    """The camera frame message: both images as base64 JPEGs, and the guideline cells."""
    return {
        "type": "frame",
        "cells": frame.guide_cells,
        "rgb": base64.b64encode(frame.rgb_jpeg).decode(),
        "depth": base64.b64encode(frame.depth_jpeg).decode(),
    }
