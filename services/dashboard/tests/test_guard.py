"""The dashboard's guard: who gets in, as pure logic (the HTTP side is tested on the real stack)."""

from __future__ import annotations

import os

from logos_dashboard.auth import Allow, Deny, Guard
from logos_shared.access import ui_token

PORT = 8765
TOKEN = "the-token"
HOST = f"127.0.0.1:{PORT}"
ORIGIN = f"http://{HOST}"
COOKIE = f"logos_ui_{PORT}={TOKEN}"


def check(method="GET", host=HOST, origin=None, cookie=None, token=None):
    return Guard(TOKEN, PORT).check(method, host, origin, cookie, token)


def test_the_token_in_the_address_sets_the_cookie_and_the_cookie_lets_in():
    assert check(token=TOKEN) == Allow(set_cookie=True)
    assert check(cookie=COOKIE) == Allow()
    assert check(host=f"localhost:{PORT}", cookie=f"other=1; {COOKIE}") == Allow()
    assert check("POST", origin=ORIGIN, cookie=COOKIE) == Allow()
    assert Guard(TOKEN, PORT).set_cookie() == f"{COOKIE}; Path=/; HttpOnly; SameSite=Strict"


def test_without_the_token_a_request_gets_401():
    for verdict in (check(), check(token="wrong"), check(cookie=f"logos_ui_{PORT}=wrong"),
                    check(cookie=f"logos_ui_9999={TOKEN}"), check(cookie="garbage;;=\x00"),
                    check(token="wrong", cookie=COOKIE)):
        assert isinstance(verdict, Deny) and verdict.status == 401, verdict


def test_another_host_or_origin_gets_403_whatever_it_holds():
    for verdict in (check(host="evil.example", cookie=COOKIE), check(host=f"192.168.1.5:{PORT}", token=TOKEN),
                    check(host=None, cookie=COOKIE), check(host="127.0.0.1:1", cookie=COOKIE),
                    check(origin="http://evil.example", cookie=COOKIE),
                    check("POST", cookie=COOKIE), check("POST", origin="null", cookie=COOKIE)):
        assert isinstance(verdict, Deny) and verdict.status == 403, verdict


def test_each_home_has_its_own_private_token(tmp_path):
    first, second = ui_token(tmp_path / "a"), ui_token(tmp_path / "b")
    assert len(first) >= 40 and first != second
    assert ui_token(tmp_path / "a") == first
    assert os.stat(tmp_path / "a" / "ui" / "token").st_mode & 0o777 == 0o600
    assert os.stat(tmp_path / "a" / "ui").st_mode & 0o777 == 0o700
