"""Cross-site protection: only the server's own pages may drive it, in every mode.

A server on loopback with no token is still reachable from any web page the user opens: the
browser will send that page's requests to 127.0.0.1, and a WebSocket has no CORS at all. The
guard is plain ASGI middleware in front of the whole app (pages, API, /ws, /viser) and refuses:

- a `Host` this server was not started for (DNS rebinding: a foreign name that resolves to
  127.0.0.1), with 400;
- a request or WebSocket handshake whose `Origin` is not the server's own, with 403;
- a request the browser marks `Sec-Fetch-Site: cross-site` or `same-site` (another port of the
  same host is same-site), unless it is a plain top-level navigation (a link to the app), 403;
- a state-changing API request (POST, PUT, PATCH, DELETE under /api/) with a body that is
  not `application/json`, with 415: a cross-site HTML form or a `no-cors` fetch cannot send
  JSON. A write with no body and no `Content-Type` (`curl -X POST`) passes this rule: a browser
  sends one only with an `Origin`, which the rule above checks.

Clients that are not browsers (curl, scripts, the test client) send no `Origin` or
`Sec-Fetch-*`, so they pass on the `Host` and content-type rules alone.
"""

from __future__ import annotations

import ipaddress
import json
from collections.abc import Iterable
from typing import Any
from urllib.parse import urlsplit

__all__ = ["LOOPBACK_HOSTS", "SameOriginGuard", "host_name"]

LOOPBACK_HOSTS = ("localhost", "127.0.0.1", "::1")
_STATE_CHANGING = frozenset({"POST", "PUT", "PATCH", "DELETE"})
_DEFAULT_PORTS = {"http": 80, "https": 443, "ws": 80, "wss": 443}
ASGIApp = Any


def host_name(host_header: str) -> str | None:
    """The host name of a `Host` header value (lower case, no port); None if malformed."""
    try:
        parts = urlsplit(f"//{host_header.strip()}")
        parts.port  # noqa: B018 (raises ValueError on a bad port)
    except ValueError:
        return None
    return parts.hostname or None


def _is_loopback(name: str) -> bool:
    if name == "localhost" or name.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


class SameOriginGuard:
    """ASGI middleware: refuses foreign hosts, foreign origins and non-JSON API writes.

    Args:
        allowed_hosts: host names the server answers to besides loopback ones; "*" answers
            to any (for a server bound to every interface, where a token guards it).
    """

    def __init__(self, app: ASGIApp, allowed_hosts: Iterable[str] = ()) -> None:
        self.app = app
        self.any_host = "*" in allowed_hosts
        self.hosts = {h.lower().strip("[]") for h in allowed_hosts if h != "*"}

    def host_allowed(self, name: str) -> bool:
        return self.any_host or name in self.hosts or _is_loopback(name)

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        refusal = self.refusal(scope)
        if refusal is None:
            await self.app(scope, receive, send)
            return
        status, detail = refusal
        if scope["type"] == "websocket":
            await receive()  # the websocket.connect message
            await send({"type": "websocket.http.response.start", "status": status, "headers": []})
            await send({"type": "websocket.http.response.body", "body": detail.encode()})
            return
        body = json.dumps({"detail": detail}).encode()
        headers = [(b"content-type", b"application/json"), (b"content-length", b"%d" % len(body))]
        await send({"type": "http.response.start", "status": status, "headers": headers})
        await send({"type": "http.response.body", "body": body})

    def refusal(self, scope: dict[str, Any]) -> tuple[int, str] | None:
        """(status, reason) if the request must be refused, else None."""
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        host = headers.get("host", "")
        name = host_name(host)
        if name is None or not self.host_allowed(name):
            return 400, f"this server does not answer to the host {host!r}"
        origin = headers.get("origin")
        if origin is not None and not self._same_origin(origin, host):
            return 403, f"requests from {origin!r} are refused: not this server's own pages"
        site = headers.get("sec-fetch-site", "")
        navigation = scope["type"] == "http" and scope["method"] == "GET" and (
            headers.get("sec-fetch-mode") == "navigate"
        )
        if site in ("cross-site", "same-site") and not navigation:
            return 403, "requests from other sites are refused: not this server's own pages"
        if (
            scope["type"] == "http"
            and scope["method"] in _STATE_CHANGING
            and scope["path"].startswith("/api/")
        ):
            kind = headers.get("content-type", "").split(";")[0].strip().lower()
            bodiless = headers.get("content-length", "0") == "0" and (
                "transfer-encoding" not in headers
            )
            if kind != "application/json" and not (bodiless and not kind):
                return 415, f"{scope['method']} {scope['path']} takes application/json" + (
                    f", not {kind}" if kind else " (no Content-Type was sent)"
                )
        return None

    @staticmethod
    def _same_origin(origin: str, host: str) -> bool:
        """Whether a page at `origin` is this server as the browser addressed it (`Host`). The
        scheme is not compared: behind a TLS proxy the page is https and the server http."""
        try:
            o, h = urlsplit(origin), urlsplit(f"//{host}")
            default = _DEFAULT_PORTS.get(o.scheme)
            return bool(o.hostname) and (o.hostname, o.port or default) == (
                h.hostname,
                h.port or default,
            )
        except ValueError:
            return False
