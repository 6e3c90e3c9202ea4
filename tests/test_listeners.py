"""Security defaults seen from the kernel: the Zenoh router listens on loopback only and does no
multicast scouting; a service opens no listener of its own, and hcg-store serves its Milvus Lite on a
unix socket only its user can reach."""

from __future__ import annotations

import os

from support.sockets import LOOPBACK, sockets_of, unix_listeners_of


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


def test_hcg_store_serves_milvus_lite_on_a_private_unix_socket_only(config, hcg_services):
    """pymilvus's own start of Milvus Lite listens on a TCP port of 127.0.0.1 that any local user reaches,
    unauthenticated; hcg-store's listens on a unix socket in a folder of mode 700 instead."""
    assert config.milvus_uri.endswith("milvus.db")  # the session's hcg-store runs on Milvus Lite
    pid = hcg_services["hcg-store"].proc.pid
    assert sockets_of(pid) == {"tcp_listen": [], "udp": []}, sockets_of(pid)
    listeners = unix_listeners_of(pid)
    assert len(listeners) == 1, listeners
    folder = listeners[0].parent
    assert folder.stat().st_uid == os.getuid() and oct(folder.stat().st_mode & 0o777) == "0o700"
