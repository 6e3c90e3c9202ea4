"""The lifecycle of a LOGOS service process: configure, serve, clean up.

A service is a small `Node` subclass that declares its queryables in `on_configure` and releases
what it holds in `on_cleanup`; `run_node` is its whole ``main()``.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import logging
import os
import signal
import threading
import time

from logos_shared.bus import Bus, Server, Subscription
from logos_shared.config import Config, load_config
from logos_shared.errors import LogosError
from logos_shared.messages.base import HealthReply, HealthRequest, health_endpoint

log = logging.getLogger("logos.node")


def package_version() -> str:
    try:
        return importlib.metadata.version("logos")
    except importlib.metadata.PackageNotFoundError:
        return "0+unknown"


class Node:
    """Base of every service: the bus session, the health queryable and the presence token."""

    service: str = ""

    def __init__(self, config: Config) -> None:
        if not self.service:
            raise TypeError(f"{type(self).__name__} must set the class attribute 'service'")
        self.config = config
        self.version = package_version()
        self.bus = Bus(config.bus, role=self.service)
        self.instance = self.bus.instance
        self._handles: list[Server | Subscription] = []
        self._token = None
        self._started = time.monotonic()

    # lifecycle -----------------------------------------------------------------------------
    def configure(self) -> None:
        """Open the bus, declare the queryables, then announce presence (present means ready)."""
        self.bus.open()
        self.serve(health_endpoint(self.service), self._health)
        self.on_configure()
        self._token = self.bus.declare_presence(self.service)
        log.info("%s %s ready as %s", self.service, self.version, self.instance)

    def cleanup(self) -> None:
        """Withdraw presence first, then the queryables, then what the subclass holds."""
        if self._token is not None:
            self._token.undeclare()
            self._token = None
        for handle in reversed(self._handles):
            handle.close()
        self._handles.clear()
        self.on_cleanup()
        self.bus.close()

    def on_configure(self) -> None:
        """Declare this service's queryables and subscriptions (override)."""

    def on_cleanup(self) -> None:
        """Release connections this service holds (override)."""

    def health_detail(self) -> dict[str, str]:
        """Extra facts for the health reply (override)."""
        return {}

    # helpers -------------------------------------------------------------------------------
    def serve(self, endpoint, handler) -> Server:
        server = self.bus.serve(endpoint, handler)
        self._handles.append(server)
        return server

    def subscribe(self, topic, callback) -> Subscription:
        sub = self.bus.subscribe(topic, callback)
        self._handles.append(sub)
        return sub

    def _health(self, _: HealthRequest) -> HealthReply:
        return HealthReply(
            service=self.service,
            instance=self.instance,
            version=self.version,
            uptime_s=round(time.monotonic() - self._started, 3),
            detail=self.health_detail(),
        )


def configure_logging(level: str = "INFO") -> None:
    logging.basicConfig(level=level.upper(), format="%(asctime)s %(levelname)s %(name)s: %(message)s", force=True)


def wait_for_signal() -> None:
    """Block until SIGTERM or SIGINT."""
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    while not stop.wait(0.5):
        pass


def run_node(node_cls: type[Node], argv: list[str] | None = None) -> int:
    """The whole ``main()`` of a service: configuration, configure, serve until a signal, cleanup."""
    parser = argparse.ArgumentParser(prog=f"logos-{node_cls.service}", description=node_cls.__doc__)
    parser.add_argument("--log-level", default=os.environ.get("LOGOS_LOG_LEVEL", "INFO"))
    args = parser.parse_args(argv)
    configure_logging(args.log_level)
    node = node_cls(load_config())
    try:
        node.configure()
    except LogosError as exc:
        log.error("%s failed to start: %s", node_cls.service, exc)
        node.cleanup()
        return 1
    except Exception:
        log.exception("%s failed to start", node_cls.service)
        node.cleanup()
        return 1
    try:
        wait_for_signal()
    finally:
        node.cleanup()
        log.info("%s stopped", node_cls.service)
    return 0
