"""The 3D view through the app's own port: viser's page at /viser/, its WebSocket at /viser.

viser binds to loopback only; the browser reaches it through these routes, so the page and the
3D view share one origin (the page can take keys even when the 3D view has focus) and one port.
"""

from __future__ import annotations

import asyncio
import contextlib
from pathlib import Path

import viser
import websockets
from fastapi import APIRouter, WebSocket
from fastapi.responses import HTMLResponse
from starlette.websockets import WebSocketDisconnect
from websockets.asyncio.client import ClientConnection

__all__ = ["router"]

router = APIRouter()
_INDEX = Path(viser.__file__).parent / "client" / "build" / "index.html"


@router.get("/viser/", include_in_schema=False)
def viser_page() -> HTMLResponse:
    """viser's own page, served from the installed client build."""
    return HTMLResponse(_INDEX.read_text(encoding="utf-8"))


@router.websocket("/viser")
async def viser_socket(ws: WebSocket) -> None:
    """The browser's end of the 3D view's WebSocket, piped to viser on loopback."""
    port: int = ws.app.state.viser_port
    offered = ws.scope.get("subprotocols", [])
    try:
        upstream = await websockets.connect(
            f"ws://127.0.0.1:{port}", subprotocols=offered or None, max_size=None, compression=None
        )
    except OSError:
        await ws.close(1011, "the 3D view is not running")
        return
    await ws.accept(subprotocol=upstream.subprotocol)
    try:
        await _pipe(ws, upstream)
    finally:
        with contextlib.suppress(Exception, WebSocketDisconnect):
            await upstream.close()
        with contextlib.suppress(Exception):
            await ws.close()


async def _pipe(ws: WebSocket, upstream: ClientConnection) -> None:
    """Copy messages both ways until either side closes."""

    async def up() -> None:
        while True:
            msg = await ws.receive()
            if msg["type"] == "websocket.disconnect":
                return
            await upstream.send(msg["bytes"] if msg.get("bytes") is not None else msg["text"])

    async def down() -> None:
        async for data in upstream:
            if isinstance(data, bytes):
                await ws.send_bytes(data)
            else:
                await ws.send_text(data)

    tasks = [asyncio.create_task(up()), asyncio.create_task(down())]
    try:
        await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    finally:
        for t in tasks:
            t.cancel()
