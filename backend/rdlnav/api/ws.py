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
  {"type": "state", ...GET /api/state..., "seat": bool, "seat_holder": id|null, "tabs": n}
  {"type": "frame", "rgb": base64 JPEG, "depth": base64 JPEG, "cells": 6x8 bools}
  {"type": "pong", "t": number}
  {"type": "ok", "action": ..., "result": ...} | {"type": "error", "error": str}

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
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

from fastapi import WebSocket, WebSocketDisconnect
from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from rdlnav.api.schemas import Tags
from rdlnav.data import StorageError
from rdlnav.live import LiveSession, SessionError
from rdlnav.live import commands as cmd
from rdlnav.world import WorldFileError

__all__ = ["MAX_FRAME_BYTES", "MAX_MESSAGE_BYTES", "ClientHub"]

log = logging.getLogger(__name__)
MAX_MESSAGE_BYTES = 16_384  # the largest message the page sends is an action with notes
MAX_FRAME_BYTES = 4 << 20  # a larger one is not even read: it closes the connection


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
    id: int
    ws: WebSocket
    outbox: asyncio.Queue = field(default_factory=lambda: asyncio.Queue(maxsize=8))
    last_seen: float = field(default_factory=time.monotonic)


class ClientHub:
    """All connected tabs, the driving seat, the broadcast loop and the dead-man watch."""

    def __init__(
        self, live: LiveSession, *, state_hz: float = 30.0, deadman_s: float = 1.0
    ) -> None:
        self.live = live
        self.state_hz, self.deadman_s = state_hz, deadman_s
        self.clients: dict[int, _Client] = {}
        self.seat: int | None = None
        self._ids = itertools.count(1)
        self._task: asyncio.Task | None = None
        self._deadman_fired = False

    # -- lifecycle -----------------------------------------------------------------------------

    def start(self) -> None:
        self._task = asyncio.get_running_loop().create_task(self._broadcast())

    async def stop(self) -> None:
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
        sender = asyncio.create_task(self._send_loop(client))
        self._send(client, {"type": "hello", "client": client.id, "seat": self.seat == client.id})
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
                    self._send(client, reply)
        except WebSocketDisconnect:
            pass
        finally:
            sender.cancel()
            self.clients.pop(client.id, None)
            if self.seat == client.id:
                self.seat = None
                self.live.submit(cmd.DeadMan())

    async def _send_loop(self, client: _Client) -> None:
        with contextlib.suppress(Exception):
            while True:
                await client.ws.send_text(await client.outbox.get())

    def _send(self, client: _Client, payload: dict[str, Any]) -> None:
        """Queue a message; a tab too slow to keep up loses old state, never blocks others."""
        text = json.dumps(payload)
        if client.outbox.full():
            with contextlib.suppress(asyncio.QueueEmpty):
                client.outbox.get_nowait()
        client.outbox.put_nowait(text)

    def _give_seat(self, client_id: int | None) -> None:
        self.seat = client_id
        self._deadman_fired = False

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
        period = 1.0 / self.state_hz
        last_frame = -1
        while True:
            await asyncio.sleep(period)
            try:
                self._watch_deadman()
                state = dict(self.live.state)
                state.update(type="state", seat_holder=self.seat, tabs=len(self.clients))
                frame = self.live.frame
                frame_msg = None
                if frame is not None and frame.version != last_frame:
                    last_frame = frame.version
                    frame_msg = {
                        "type": "frame",
                        "cells": frame.guide_cells,
                        "rgb": base64.b64encode(frame.rgb_jpeg).decode(),
                        "depth": base64.b64encode(frame.depth_jpeg).decode(),
                    }
                for client in list(self.clients.values()):
                    self._send(client, state | {"seat": self.seat == client.id})
                    if frame_msg is not None:
                        self._send(client, frame_msg)
            except Exception:  # the broadcast must outlive any one bad tick
                log.exception("broadcast failed")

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
