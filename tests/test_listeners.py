"""Security defaults seen from the kernel: the Zenoh router listens on loopback only and does no
multicast scouting; a service opens no listener of its own."""

from __future__ import annotations

from support.sockets import LOOPBACK, sockets_of


def test_the_router_listens_on_loopback_only_without_multicast(config, router):
    port = int(config.bus.router_endpoint.rsplit(":", 1)[1])
    sockets = sockets_of(router.pid)
    assert sockets["tcp_listen"], "the router has no listening socket"
    assert {p for _, p in sockets["tcp_listen"]} == {port}
    assert {a for a, _ in sockets["tcp_listen"]} <= LOOPBACK, sockets
    assert sockets["udp"] == [], f"UDP sockets (multicast scouting?): {sockets['udp']}"


def test_a_service_opens_no_listener(spawn):
    echo = spawn(["tests/support/echo_node.py"], "echo")
    sockets = sockets_of(echo.proc.pid)
    assert sockets == {"tcp_listen": [], "udp": []}, sockets
