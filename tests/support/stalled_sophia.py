"""A stand-in for sophia (it comes as sophia's role) that accepts every goal and never makes progress:
what a caller following a goal sees when sophia, or the router, dies mid-goal."""

from __future__ import annotations

import sys

from logos_shared.messages import sophia
from logos_shared.node import Node, run_node


class StalledSophia(Node):
    service = sophia.SERVICE

    def on_configure(self) -> None:
        self.serve(sophia.ACHIEVE, lambda _request: sophia.AchieveAccepted(goal_id="stalled"))

if __name__ == "__main__":
    sys.exit(run_node(StalledSophia))
