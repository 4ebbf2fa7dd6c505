"""Access control: with RDLNAV_TOKEN set, every route and every WebSocket needs the token.

Scripts send `Authorization: Bearer <token>`. Browsers log in once at /login, which opens a
session: a random id (never the token) in a cookie that is HttpOnly, SameSite=Strict and, over
https, Secure. A session lasts 12 hours from login, a fixed lifetime that use does not extend,
or until /logout ends it. Sessions live in the server's memory only: restarting the server logs
every browser out. SameSite=Strict, because no page needs the cookie on a request that another
site starts: a link to the app from elsewhere lands on the login page.

Wrong tokens are counted per client address. After 5 in a minute, that address gets 429 with
`Retry-After` for every token it sends (bearer or login form, right or wrong) until the oldest of
them is a minute old; a browser that is logged in keeps working. Behind a proxy, the address is
the one uvicorn takes from `X-Forwarded-For` when it trusts the proxy (FORWARDED_ALLOW_IPS,
loopback by default), else the proxy's own, shared by all its clients. "Over https" is read
from the request's scheme, which uvicorn likewise sets from `X-Forwarded-Proto` only for a
trusted proxy; the gate reads neither header itself.

The gate is plain ASGI middleware in front of the whole app, so nothing routed (pages, API,
/ws, the 3D view's /viser channel, static files, /docs) is reachable without it; viser itself
listens on loopback only. Refused WebSocket handshakes get an HTTP 401 (or 429), like the API.
"""

from __future__ import annotations

import hmac
import html
import json
import math
import re
import secrets
import time
from collections import OrderedDict, deque
from dataclasses import dataclass
from functools import lru_cache
from string import Template
from typing import Any
from urllib.parse import parse_qs, quote, urlsplit

from starlette.requests import cookie_parser

from rdlnav.settings import PROJECT_ROOT

__all__ = ["COOKIE", "Sessions", "Throttle", "TokenGate", "login_page", "safe_next"]

COOKIE = "rdlnav_session"
SESSION_LIFETIME_S = 12 * 3600
MAX_SESSIONS = 1000  # past this many open sessions, a login ends the oldest
WRONG_TOKENS = 5  # per client address and window; then 429
WRONG_TOKEN_WINDOW_S = 60.0
MAX_ADDRESSES = 10_000  # client addresses whose wrong tokens are remembered
_MAX_FORM = 4096  # the login form is one short field
_UNSAFE_IN_NEXT = re.compile(r"[\\\x00-\x1f\x7f-\x9f]")  # a backslash or a control character
_PLAIN_URL_CHARS = "/?#[]@!$&'()*+,;=:%~"  # kept as they are in a redirect target
_HTML = (b"content-type", b"text/html; charset=utf-8")
_JSON = (b"content-type", b"application/json")
ASGIApp = Any


def _now() -> float:
    return time.monotonic()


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


class Sessions:
    """Login sessions: random ids, kept in memory until they expire or log out."""

    def __init__(
        self, *, lifetime_s: float = SESSION_LIFETIME_S, limit: int = MAX_SESSIONS
    ) -> None:
        self.lifetime_s, self.limit = lifetime_s, limit
        self._expiry: dict[str, float] = {}  # in the order opened, so the oldest first

    def open(self) -> str:
        """A new session's id; past `limit` open sessions, the oldest ends."""
        now = _now()
        self._expiry = {sid: t for sid, t in self._expiry.items() if t > now}
        while len(self._expiry) >= self.limit:
            del self._expiry[next(iter(self._expiry))]
        sid = secrets.token_urlsafe(32)
        self._expiry[sid] = now + self.lifetime_s
        return sid

    def valid(self, sid: str | None) -> bool:
        """Whether `sid` is an open session that has not expired."""
        expiry = self._expiry.get(sid) if sid else None
        if expiry is not None and expiry <= _now():
            del self._expiry[sid]  # type: ignore[arg-type]
            return False
        return expiry is not None

    def close(self, sid: str | None) -> None:
        """End a session (logout); an unknown id is ignored."""
        if sid:
            self._expiry.pop(sid, None)


class Throttle:
    """Wrong tokens per client address in a sliding window, for at most `max_addresses`."""

    def __init__(
        self,
        *,
        limit: int = WRONG_TOKENS,
        window_s: float = WRONG_TOKEN_WINDOW_S,
        max_addresses: int = MAX_ADDRESSES,
    ) -> None:
        self.limit, self.window_s, self.max_addresses = limit, window_s, max_addresses
        self._wrong: OrderedDict[str, deque[float]] = OrderedDict()  # least recently wrong first

    def retry_after(self, address: str) -> int | None:
        """Whole seconds until `address` may try a token again; None if it may now."""
        times = self._recent(address)
        if len(times) < self.limit:
            return None
        return max(1, math.ceil(times[0] + self.window_s - _now()))

    def wrong(self, address: str) -> None:
        """Count a wrong token from `address`; past `max_addresses`, the one least recently
        wrong is forgotten."""
        times = self._recent(address)
        times.append(_now())
        self._wrong[address] = times
        self._wrong.move_to_end(address)
        while len(self._wrong) > self.max_addresses:
            self._wrong.popitem(last=False)

    def __len__(self) -> int:
        return len(self._wrong)

    def _recent(self, address: str) -> deque[float]:
        times = self._wrong.get(address) or deque(maxlen=self.limit)
        while times and times[0] <= _now() - self.window_s:
            times.popleft()
        if not times:
            self._wrong.pop(address, None)
        return times


@dataclass(frozen=True)
class _Refusal:
    status: int  # 401 (no or wrong token) or 429 (too many wrong tokens)
    retry_after: int | None = None

    def headers(self) -> list[tuple[bytes, bytes]]:
        if self.retry_after is None:
            return [(b"www-authenticate", b"Bearer")]
        return [(b"retry-after", str(self.retry_after).encode())]

    def detail(self) -> str:
        if self.retry_after is not None:
            return f"too many wrong tokens: try again in {self.retry_after} s"
        return (
            "authentication required: send 'Authorization: Bearer <token>' "
            "(RDLNAV_TOKEN), or log in at /login"
        )


def _address(scope: dict[str, Any]) -> str:
    client = scope.get("client")
    return str(client[0]) if client else "?"


def _session_id(headers: dict[str, str]) -> str | None:
    return cookie_parser(headers.get("cookie", "")).get(COOKIE)


def _cookie(scope: dict[str, Any], value: str, max_age: int) -> tuple[bytes, bytes]:
    secure = "; Secure" if scope.get("scheme") == "https" else ""
    attributes = f"Path=/; Max-Age={max_age}; HttpOnly; SameSite=Strict{secure}"
    return b"set-cookie", f"{COOKIE}={value}; {attributes}".encode()


class TokenGate:
    """ASGI middleware: lets a request through only with the token or a login session."""

    def __init__(self, app: ASGIApp, token: str) -> None:
        if not token:
            raise ValueError("TokenGate needs a non-empty token")
        self.app, self.token = app, token
        self.sessions, self.throttle = Sessions(), Throttle()

    def refusal(self, scope: dict[str, Any], headers: dict[str, str]) -> _Refusal | None:
        """Why a request may not pass (no token, a wrong one, too many wrong); None if it may."""
        if self.sessions.valid(_session_id(headers)):
            return None
        auth = headers.get("authorization", "")
        if auth[:7].lower() != "bearer ":
            return _Refusal(401)
        return self._try_token(_address(scope), auth[7:].strip())

    def _try_token(self, address: str, given: str) -> _Refusal | None:
        if (wait := self.throttle.retry_after(address)) is not None:
            return _Refusal(429, wait)
        if hmac.compare_digest(given.encode(), self.token.encode()):
            return None
        self.throttle.wrong(address)
        return _Refusal(401)

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        if scope["type"] == "http" and scope["path"] in ("/login", "/logout"):
            await self._login(scope, receive, send)
            return
        headers = _headers(scope)
        refusal = self.refusal(scope, headers)
        if refusal is None:
            await self.app(scope, receive, send)
        elif scope["type"] == "websocket":
            await _refuse_websocket(scope, receive, send, refusal)
        else:
            await _refuse_http(scope, headers, send, refusal)

    async def _login(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        headers = _headers(scope)
        if scope["path"] == "/logout":
            self.sessions.close(_session_id(headers))
            await _respond(send, 303, b"", [(b"location", b"/login"), _cookie(scope, "", 0)])
            return
        if scope["method"] != "POST":
            query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
            page = login_page(next_path=safe_next(query.get("next", ["/"])[0]))
            await _respond(send, 200, page, [_HTML])
            return
        form = await _read_form(receive)
        if form is None:
            await _respond(send, 413, b'{"detail": "login form too large"}', [_JSON])
            return
        target = safe_next(form.get("next", ["/"])[0])
        refusal = self._try_token(_address(scope), form.get("token", [""])[0])
        if refusal is None:
            self.sessions.close(_session_id(headers))
            cookie = _cookie(scope, self.sessions.open(), int(self.sessions.lifetime_s))
            await _respond(send, 303, b"", [(b"location", target.encode()), cookie])
            return
        if refusal.status == 401:
            page, extra = login_page(next_path=target, error="wrong token"), []
        else:
            page, extra = login_page(next_path=target, error=refusal.detail()), refusal.headers()
        await _respond(send, refusal.status, page, [_HTML, *extra])


async def _read_form(receive: Any) -> dict[str, list[str]] | None:
    """The login form's fields; None if it is over `_MAX_FORM` bytes."""
    body = b""
    while True:
        msg = await receive()
        body += msg.get("body", b"")
        if len(body) > _MAX_FORM:
            return None
        if not msg.get("more_body"):
            return parse_qs(body.decode("utf-8", "replace"))


async def _refuse_websocket(
    scope: dict[str, Any], receive: Any, send: Any, refusal: _Refusal
) -> None:
    await receive()  # websocket.connect
    if "websocket.http.response" not in scope.get("extensions", {}):
        await send({"type": "websocket.close", "code": 1008})  # the server answers 403
        return
    body = json.dumps({"detail": refusal.detail()}).encode()
    headers = [_JSON, *refusal.headers(), (b"content-length", str(len(body)).encode())]
    start = {"type": "websocket.http.response.start", "status": refusal.status}
    await send(start | {"headers": headers})
    await send({"type": "websocket.http.response.body", "body": body})


async def _refuse_http(
    scope: dict[str, Any], headers: dict[str, str], send: Any, refusal: _Refusal
) -> None:
    path = scope["path"]
    wants_page = scope["method"] == "GET" and "text/html" in headers.get("accept", "")
    if refusal.status == 401 and wants_page and not path.startswith("/api"):
        query = scope.get("query_string", b"").decode("latin-1")
        target = path + (f"?{query}" if query else "")
        await _respond(send, 303, b"", [(b"location", f"/login?next={quote(target)}".encode())])
        return
    body = json.dumps({"detail": refusal.detail()}).encode()
    await _respond(send, refusal.status, body, [_JSON, *refusal.headers()])


async def _respond(send: Any, status: int, body: bytes, headers: list[tuple[bytes, bytes]]) -> None:
    headers = [*headers, (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
