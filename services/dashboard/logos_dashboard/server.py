"""The dashboard's web side: the page, its vendored libraries, the live stream and the JSON API.

Listens on 127.0.0.1 only. Every request passes the `Guard` first; one that fails it gets 401 or 403
and a one-line reason, nothing else.
"""

from __future__ import annotations

import base64
import hashlib
import json
import logging
import queue
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

import msgspec

from logos_dashboard.actions import PAGE_REQUEST, Actions
from logos_dashboard.auth import LOOPBACK, Allow, Guard
from logos_dashboard.live import LiveView
from logos_shared.errors import LogosError, Unavailable, decode_failure
from logos_shared.messages.base import ErrorCode

log = logging.getLogger("logos.dashboard")

HERE = Path(__file__).resolve().parent
STATIC = HERE / "static"
NODE_MODULES = HERE.parent / "node_modules"
"""Where ``scripts/setup`` installs the front-end libraries (``npm ci`` beside package.json)."""

VENDOR = {
    "cytoscape.mjs": "cytoscape/dist/cytoscape.esm.min.mjs",
    "three.module.js": "three/build/three.module.js",
    "three.core.js": "three/build/three.core.js",
    "OrbitControls.js": "three/examples/jsm/controls/OrbitControls.js",
}
"""The library files the page loads, by the name it loads them under."""

IMPORT_MAP = json.dumps({"imports": {"three": "/vendor/three.module.js"}})
"""The page's import map (the libraries import ``three`` by its bare name), inlined into index.html."""
_IMPORT_MAP_HASH = base64.b64encode(hashlib.sha256(IMPORT_MAP.encode()).digest()).decode()

TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
         ".mjs": "text/javascript; charset=utf-8", ".css": "text/css; charset=utf-8", ".png": "image/png"}
MAX_BODY = 64 * 1024
KEEPALIVE_S = 15.0

SECURITY_HEADERS = {
    "Content-Security-Policy": (f"default-src 'self'; script-src 'self' 'sha256-{_IMPORT_MAP_HASH}'; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; "
                                "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'"),
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-store",
}

HTTP_STATUS = {ErrorCode.BAD_REQUEST: 400, ErrorCode.NOT_FOUND: 404, ErrorCode.INVALID_CHANGE: 409,
               ErrorCode.UNAVAILABLE: 503, ErrorCode.TIMEOUT: 504, ErrorCode.VERSION_MISMATCH: 502,
               ErrorCode.INTERNAL: 500}


class DashboardServer(ThreadingHTTPServer):
    """The HTTP server of one dashboard; `start` serves on a thread of its own."""

    daemon_threads = True

    def __init__(self, port: int, guard: Guard, live: LiveView, actions: Actions) -> None:
        self.guard, self.live, self.actions = guard, live, actions
        try:
            super().__init__((LOOPBACK, port), Handler)
        except OSError as exc:
            raise Unavailable(f"the dashboard cannot listen on {LOOPBACK}:{port}: {exc.strerror} "
                              f"(set [ui] port or LOGOS_UI_PORT)", port=str(port)) from exc
        self._thread = threading.Thread(target=self.serve_forever, name="dashboard-http", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self.live.close()
        self.shutdown()
        self.server_close()


class Handler(BaseHTTPRequestHandler):
    server: DashboardServer
    protocol_version = "HTTP/1.1"
    timeout = 30
    """Seconds a connection may stay silent while a request is read (the live stream writes on)."""

    def log_message(self, format: str, *args) -> None:  # noqa: A002 - the base class's name
        log.debug("%s %s", self.address_string(), format % args)

    # entry points --------------------------------------------------------------------------
    def do_GET(self) -> None:  # noqa: N802 - http.server's naming
        url = urlsplit(self.path)
        verdict = self._admit(url)
        if verdict is None:
            return
        if verdict.set_cookie:  # drop the token from the address bar once the cookie is set
            self._send(303, b"", "text/plain", {"Location": url.path or "/", "Set-Cookie": self.server.guard.set_cookie()})
        elif url.path == "/":
            page = (STATIC / "index.html").read_text().replace("{{IMPORT_MAP}}", IMPORT_MAP)
            self._send(200, page.encode(), TYPES[".html"])
        elif url.path.startswith("/static/"):
            self._file(STATIC / url.path.removeprefix("/static/"), within=STATIC)
        elif url.path.startswith("/vendor/") and url.path.removeprefix("/vendor/") in VENDOR:
            self._file(NODE_MODULES / VENDOR[url.path.removeprefix("/vendor/")], within=NODE_MODULES)
        elif url.path == "/events":
            self._stream()
        elif url.path == "/api/state":
            self._json(200, self.server.live.snapshot())
        else:
            self._send(404, b"not found\n", "text/plain")

    def do_POST(self) -> None:  # noqa: N802
        url = urlsplit(self.path)
        if self._admit(url) is None:
            return
        if url.path != "/api":
            self._send(404, b"not found\n", "text/plain")
            return
        length = self.headers.get("Content-Length", "")
        if not length.isdigit() or int(length) > MAX_BODY:
            self._error(400, "bad_request", f"a request needs a Content-Length of at most {MAX_BODY} bytes")
            return
        length = int(length)
        body = self.rfile.read(length)
        try:
            request = PAGE_REQUEST.decode(body)
        except msgspec.DecodeError as exc:
            self._json(400, msgspec.to_builtins(decode_failure(exc).to_error()))
            return
        try:
            reply = self.server.actions.answer(request)
        except LogosError as exc:
            error = exc.to_error()
            self._json(HTTP_STATUS.get(error.code, 500), msgspec.to_builtins(error))
            return
        self._json(200, msgspec.to_builtins(reply))

    def _refuse_method(self) -> None:
        if self._admit(urlsplit(self.path)) is not None:
            self._send(405, b"method not allowed\n", "text/plain", {"Allow": "GET, POST"})

    do_PUT = do_DELETE = do_PATCH = do_HEAD = do_OPTIONS = _refuse_method

    # helpers -------------------------------------------------------------------------------
    def _admit(self, url) -> Allow | None:
        """The guard's verdict; a refusal is answered here (status and reason) and gives None."""
        tokens = parse_qs(url.query).get("token")
        verdict = self.server.guard.check(self.command, self.headers.get("Host"), self.headers.get("Origin"),
                                          self.headers.get("Cookie"), tokens[0] if tokens else None)
        if isinstance(verdict, Allow):
            return verdict
        self._send(verdict.status, f"{verdict.status}: {verdict.reason}\n".encode(), "text/plain")
        return None

    def _send(self, status: int, body: bytes, kind: str, headers: dict[str, str] | None = None) -> None:
        self.send_response(status)
        for name, value in {**SECURITY_HEADERS, **(headers or {}), "Content-Type": kind,
                            "Content-Length": str(len(body))}.items():
            self.send_header(name, value)
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status: int, data) -> None:
        self._send(status, json.dumps(data).encode(), "application/json")

    def _error(self, status: int, code: str, message: str) -> None:
        self._json(status, {"type": "error", "code": code, "message": message, "detail": {}})

    def _file(self, path: Path, within: Path | None = None) -> None:
        path = path.resolve()
        if within is not None and not path.is_relative_to(within.resolve()) or not path.is_file():
            self._send(404, b"not found\n", "text/plain")
            return
        self._send(200, path.read_bytes(), TYPES.get(path.suffix, "application/octet-stream"))

    def _stream(self) -> None:
        """Server-sent events: the current picture, then every piece of news, until the page goes."""
        page = self.server.live.connect()
        self.send_response(200)
        for name, value in {**SECURITY_HEADERS, "Content-Type": "text/event-stream", "Connection": "close"}.items():
            self.send_header(name, value)
        self.end_headers()
        self.close_connection = True
        try:
            while True:
                try:
                    news = page.get(timeout=KEEPALIVE_S)
                except queue.Empty:
                    self.wfile.write(b": keep-alive\n\n")
                    self.wfile.flush()
                    continue
                if news is None:
                    return
                self.wfile.write(f"event: {news.kind}\ndata: {json.dumps(news.data)}\n\n".encode())
                self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError):
            pass
        finally:
            self.server.live.disconnect(page)
