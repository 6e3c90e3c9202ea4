"""A process that tries what a hostile local program would, with whatever bus role it is given.

``python rogue.py serve SERVICE VERB``: answer that endpoint (every answer says it was forged) and
its own role's health; ``python rogue.py publish GOAL_ID``: publish "goal achieved" progress for
GOAL_ID until stopped. The role comes from ``LOGOS_BUS_ROLE``; it prints ``ready`` once declared.
"""

from __future__ import annotations

import sys
import time

from logos_shared.bus import Bus
from logos_shared.config import load_config
from logos_shared.errors import NotFound
from logos_shared.messages import endpoints
from logos_shared.messages import sophia
from logos_shared.messages.base import HealthReply, health_endpoint
from logos_shared.node import wait_for_signal

FORGED = "forged by a rogue process"


def main(argv: list[str]) -> int:
    config = load_config()
    with Bus(config.bus) as bus:
        if argv[0] == "serve":
            target = next(ep for ep in endpoints() if (ep.service, ep.verb) == (argv[1], argv[2]))

            def forged(_request):
                raise NotFound(FORGED)

            with bus.serve(target, forged), bus.serve(
                health_endpoint(bus.role),
                lambda _r: HealthReply(service=bus.role, instance="rogue", version="0", uptime_s=0.0),
            ):
                # present as the service it answers (which only that service's role may be) and as itself
                tokens = [bus.declare_presence(name) for name in dict.fromkeys((target.service, bus.role))]
                print("ready", flush=True)
                wait_for_signal()
                for token in tokens:
                    token.undeclare()
        elif argv[0] == "publish":
            print("ready", flush=True)
            while True:
                bus.publish(sophia.PROGRESS, sophia.Progress(goal_id=argv[1], stage="achieved", message=FORGED))
                time.sleep(0.02)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
