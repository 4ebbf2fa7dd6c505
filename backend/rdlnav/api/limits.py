"""Request body size limit: no route takes more than MAX_BODY bytes (uploads included).

The largest legitimate body is a labeler bulk action on 10,000 episode ids (~100 KB). A larger
body is refused with 413 before a route sees it, whether it declares its length or streams.
"""

from __future__ import annotations

import json
from typing import Any

__all__ = ["MAX_BODY", "BodyLimit"]

MAX_BODY = 1 << 20  # 1 MiB


class BodyLimit:
    """ASGI middleware: 413 for HTTP request bodies over `limit` bytes."""

    def __init__(self, app: Any, limit: int = MAX_BODY) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope.get("headers", [])).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.limit:
            await self._refuse(send)
            return
        # Read the whole body first (it is at most `limit` bytes), then replay it to the app:
        # an error raised mid-read would be turned into a 400 by the route's body parsing.
        messages, seen = [], 0
        while True:
            message = await receive()
            messages.append(message)
            if message["type"] != "http.request":
                break
            seen += len(message.get("body", b""))
            if seen > self.limit:
                await self._refuse(send)
                return
            if not message.get("more_body"):
                break
        pending = iter(messages)

        async def replay() -> dict[str, Any]:
            return next(pending, None) or await receive()

        await self.app(scope, replay, send)

    async def _refuse(self, send: Any) -> None:
        body = json.dumps({"detail": f"request body over {self.limit} bytes"}).encode()
        await send(
            {
                "type": "http.response.start",
                "status": 413,
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"content-length", str(len(body)).encode()),
                ],
            }
        )
        await send({"type": "http.response.body", "body": body})
