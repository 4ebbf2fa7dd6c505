"""Access control: with RDLNAV_TOKEN set, every route and every WebSocket needs the token.

Scripts send `Authorization: Bearer <token>`. Browsers log in once at /login, which sets an
HttpOnly cookie holding an HMAC of the token (never the token itself). The gate is plain ASGI
middleware in front of the whole app, so nothing routed (pages, API, /ws, the 3D view's /viser
channel, static files, /docs) is reachable without it; viser itself listens on loopback only.
Refused WebSocket handshakes get an HTTP 401, like the API.
"""

from __future__ import annotations

import hashlib
import hmac
import html
import json
import re
from functools import lru_cache
from http.cookies import SimpleCookie
from string import Template
from typing import Any
from urllib.parse import parse_qs, quote, urlsplit

from rdlnav.settings import PROJECT_ROOT

__all__ = ["COOKIE", "TokenGate", "login_page", "safe_next", "session_value"]

COOKIE = "rdlnav_session"
_MAX_FORM = 4096  # the login form is one short field
_UNSAFE_IN_NEXT = re.compile(r"[\\\x00-\x1f\x7f-\x9f]")  # a backslash or a control character
_PLAIN_URL_CHARS = "/?#[]@!$&'()*+,;=:%~"  # kept as they are in a redirect target
ASGIApp = Any


def session_value(token: str) -> str:
    """The cookie value for a token: an HMAC, so the cookie does not reveal the token."""
    return hmac.new(token.encode(), b"rdlnav-session-v1", hashlib.sha256).hexdigest()


def _headers(scope: dict[str, Any]) -> dict[str, str]:
    return {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}


def safe_next(target: str) -> str:
    r"""`target` if a browser would resolve it to a path on this server, else "/".

    Browsers drop tabs and newlines from a URL and read a backslash as a slash, so `/\host`
    and `/\t/host` are as foreign as `//host`: a target with a backslash or any control
    character is refused outright, and what is left must be a path (no scheme, no host, no
    leading `//`). The path is percent-encoded where it is not plain ASCII, so that it is
    always a valid header value.
    """
    if not target.startswith("/") or target.startswith("//") or _UNSAFE_IN_NEXT.search(target):
        return "/"
    parts = urlsplit(target)
    if parts.scheme or parts.netloc:
        return "/"
    return quote(target, safe=_PLAIN_URL_CHARS)


_LOGIN_PAGE = PROJECT_ROOT / "frontend" / "login.html"  # a string.Template: $next, $error


@lru_cache(maxsize=1)
def _login_template() -> Template:
    return Template(_LOGIN_PAGE.read_text(encoding="utf-8"))


def login_page(*, next_path: str, error: str = "") -> bytes:
    """The login form, sending the browser on to `next_path` once the token is right."""
    page = _login_template().substitute(next=html.escape(next_path), error=html.escape(error))
    return page.encode()


class TokenGate:
    """ASGI middleware: lets a request through only with the token or the login cookie."""

    def __init__(self, app: ASGIApp, token: str) -> None:
        if not token:
            raise ValueError("TokenGate needs a non-empty token")
        self.app, self.token, self.session = app, token, session_value(token)

    def authorized(self, headers: dict[str, str]) -> bool:
        auth = headers.get("authorization", "")
        if auth[:7].lower() == "bearer " and hmac.compare_digest(
            auth[7:].strip().encode(), self.token.encode()
        ):
            return True
        jar = SimpleCookie()
        try:
            jar.load(headers.get("cookie", ""))
        except Exception:  # noqa: BLE001 (a malformed cookie header is just no cookie)
            return False
        morsel = jar.get(COOKIE)
        return morsel is not None and hmac.compare_digest(morsel.value, self.session)

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        if scope["type"] == "http" and scope["path"] in ("/login", "/logout"):
            await self._login(scope, receive, send)
            return
        headers = _headers(scope)
        if self.authorized(headers):
            await self.app(scope, receive, send)
        elif scope["type"] == "websocket":
            await self._refuse_websocket(scope, receive, send)
        else:
            await self._refuse_http(scope, headers, send)

    async def _refuse_websocket(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        await receive()  # websocket.connect
        if "websocket.http.response" in scope.get("extensions", {}):
            body = b'{"detail": "authentication required"}'
            await send(
                {
                    "type": "websocket.http.response.start",
                    "status": 401,
                    "headers": [
                        (b"content-type", b"application/json"),
                        (b"www-authenticate", b"Bearer"),
                        (b"content-length", str(len(body)).encode()),
                    ],
                }
            )
            await send({"type": "websocket.http.response.body", "body": body})
        else:  # a server without the extension: refuse the handshake (HTTP 403)
            await send({"type": "websocket.close", "code": 1008})

    async def _refuse_http(self, scope: dict[str, Any], headers: dict[str, str], send: Any) -> None:
        path = scope["path"]
        wants_page = scope["method"] == "GET" and "text/html" in headers.get("accept", "")
        if wants_page and not path.startswith("/api"):
            query = scope.get("query_string", b"").decode("latin-1")
            target = path + (f"?{query}" if query else "")
            await _respond(send, 303, b"", [(b"location", f"/login?next={quote(target)}".encode())])
            return
        body = json.dumps(
            {
                "detail": "authentication required: send 'Authorization: Bearer <token>' "
                "(RDLNAV_TOKEN), or log in at /login"
            }
        ).encode()
        await _respond(
            send,
            401,
            body,
            [(b"content-type", b"application/json"), (b"www-authenticate", b"Bearer")],
        )

    async def _login(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["path"] == "/logout":
            cookie = f"{COOKIE}=; Path=/; Max-Age=0; HttpOnly; SameSite=Strict".encode()
            await _respond(send, 303, b"", [(b"location", b"/login"), (b"set-cookie", cookie)])
            return
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        if scope["method"] != "POST":
            page = login_page(next_path=safe_next(query.get("next", ["/"])[0]))
            await _respond(send, 200, page, [(b"content-type", b"text/html; charset=utf-8")])
            return
        body = b""
        while True:
            msg = await receive()
            body += msg.get("body", b"")
            if len(body) > _MAX_FORM:
                await _respond(send, 413, b'{"detail": "login form too large"}', [])
                return
            if not msg.get("more_body"):
                break
        form = parse_qs(body.decode("utf-8", "replace"))
        given = form.get("token", [""])[0]
        target = safe_next(form.get("next", ["/"])[0])
        if hmac.compare_digest(given.encode(), self.token.encode()):
            cookie = f"{COOKIE}={self.session}; Path=/; HttpOnly; SameSite=Strict".encode()
            await _respond(
                send, 303, b"", [(b"location", target.encode()), (b"set-cookie", cookie)]
            )
            return
        page = login_page(next_path=target, error="wrong token")
        await _respond(send, 401, page, [(b"content-type", b"text/html; charset=utf-8")])


async def _respond(send: Any, status: int, body: bytes, headers: list[tuple[bytes, bytes]]) -> None:
    headers = [*headers, (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
