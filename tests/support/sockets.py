"""What the kernel says about this machine's sockets (/proc/net): who listens where."""

from __future__ import annotations

import os
from pathlib import Path

LOOPBACK = {"0100007F", "00000000000000000000000001000000", "0000000000000000FFFF00000100007F"}
LISTEN = "0A"


def _table(kind: str) -> list[list[str]]:
    rows = []
    for name in (kind, f"{kind}6"):
        rows += [line.split() for line in Path("/proc/net", name).read_text().splitlines()[1:]]
    return rows


def listening_addresses(port: int) -> set[str]:
    """Local addresses (kernel hex form) of the TCP sockets listening on `port`."""
    found = set()
    for fields in _table("tcp"):
        address, _, port_hex = fields[1].partition(":")
        if fields[3] == LISTEN and int(port_hex, 16) == port:
            found.add(address)
    return found


def socket_inodes(pid: int) -> set[str]:
    """Inodes of the sockets process `pid` holds open."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[len("socket:["):-1])
    return inodes


def sockets_of(pid: int) -> dict[str, list[tuple[str, int]]]:
    """The process's TCP listening sockets and UDP sockets as (hex address, port) pairs."""
    mine = socket_inodes(pid)
    out: dict[str, list[tuple[str, int]]] = {"tcp_listen": [], "udp": []}
    for kind, key in (("tcp", "tcp_listen"), ("udp", "udp")):
        for fields in _table(kind):
            if fields[9] not in mine or (kind == "tcp" and fields[3] != LISTEN):
                continue
            address, _, port_hex = fields[1].partition(":")
            out[key].append((address, int(port_hex, 16)))
    return out


def unix_listeners_of(pid: int) -> list[Path]:
    """The filesystem paths of the unix sockets process `pid` listens on."""
    mine = socket_inodes(pid)
    found = []
    for line in Path("/proc/net/unix").read_text().splitlines()[1:]:
        fields = line.split()
        # Num RefCount Protocol Flags Type St Inode Path; flag 00010000 is __SO_ACCEPTCON (listening)
        if len(fields) >= 8 and fields[6] in mine and int(fields[3], 16) & 0x10000:
            found.append(Path(fields[7]))
    return found
