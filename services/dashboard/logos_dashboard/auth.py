"""Who may use the dashboard: the home's UI token in the URL once, a cookie after that, loopback only.

The token is the home's (`logos_shared.access.ui_token`), as its bus credentials are. A request is refused unless its ``Host`` is the
dashboard's loopback address (no DNS rebinding), any ``Origin`` it carries is the dashboard's own, a
request that changes something carries that ``Origin``, and it holds the token (query or cookie).
"""

from __future__ import annotations

import hmac
from http.cookies import CookieError, SimpleCookie

import msgspec

LOOPBACK = "127.0.0.1"


class Allow(msgspec.Struct, frozen=True):
    set_cookie: bool = False
    """The token came in the URL: answer with the cookie (and a redirect that drops it from the URL)."""


class Deny(msgspec.Struct, frozen=True):
    status: int
    """401 without a valid token, 403 for another Host or Origin."""
    reason: str


class Guard:
    """Decides each HTTP request of the dashboard listening on loopback at `port`."""

    def __init__(self, token: str, port: int) -> None:
        self._token = token
        self.cookie_name = f"logos_ui_{port}"  # cookies ignore ports: one name per dashboard
        self._hosts = frozenset({f"{LOOPBACK}:{port}", f"localhost:{port}"})
        self._origins = frozenset(f"http://{h}" for h in self._hosts)

    def check(self, method: str, host: str | None, origin: str | None, cookie: str | None,
              query_token: str | None) -> Allow | Deny:
        if host not in self._hosts:
            return Deny(403, f"the dashboard answers only as {LOOPBACK}, not {host!r}")
        if origin is not None and origin not in self._origins:
            return Deny(403, f"requests from {origin!r} are not allowed")
        if method not in ("GET", "HEAD") and origin is None:
            return Deny(403, "a request that changes something must come from the dashboard's page")
        if query_token is not None:
            if self._same(query_token):
                return Allow(set_cookie=True)
            return Deny(401, "wrong token: open the address that 'logos up' printed")
        if self._same(self._cookie_value(cookie)):
            return Allow()
        return Deny(401, "no token: open the address that 'logos up' printed")

    def set_cookie(self) -> str:
        """The ``Set-Cookie`` value that lets this browser in from now on."""
        return f"{self.cookie_name}={self._token}; Path=/; HttpOnly; SameSite=Strict"

    def _cookie_value(self, header: str | None) -> str | None:
        if not header:
            return None
        jar = SimpleCookie()
        try:
            jar.load(header)
        except CookieError:
            return None
        morsel = jar.get(self.cookie_name)
        return morsel.value if morsel is not None else None

    def _same(self, given: str | None) -> bool:
        return given is not None and hmac.compare_digest(given.encode(), self._token.encode())
