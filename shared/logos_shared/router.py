"""The Zenoh router of a single-machine LOGOS deployment (``python -m logos_shared.router``)."""

from __future__ import annotations

import logging
import sys

from logos_shared.access import private_folder
from logos_shared.bus import Bus
from logos_shared.config import load_config
from logos_shared.node import configure_logging, wait_for_signal

log = logging.getLogger("logos.router")


def main() -> int:
    configure_logging()
    config = load_config()
    private_folder(config.home_path)
    with Bus(config.bus, mode="router") as bus:
        with bus.declare_presence("router"):
            log.info("router listening on %s", config.bus.router_endpoint)
            print(f"router ready {config.bus.router_endpoint}", flush=True)
            wait_for_signal()
    log.info("router stopped")
    return 0


if __name__ == "__main__":
    sys.exit(main())
