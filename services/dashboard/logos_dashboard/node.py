"""The dashboard process: follows the bus for the pages and answers their requests through it."""

from __future__ import annotations

import logging

import msgspec

from logos_dashboard.actions import Actions
from logos_dashboard.auth import Guard
from logos_dashboard.live import LiveView
from logos_dashboard.server import DashboardServer
from logos_shared import records
from logos_shared.access import ui_token
from logos_shared.records.entities import ENTITY
from logos_shared.errors import LogosError
from logos_shared.messages import dashboard as msg
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import sophia, talos
from logos_shared.node import Node, run_node

log = logging.getLogger("logos.dashboard")


class DashboardNode(Node):
    """The web dashboard on 127.0.0.1 (``[ui] port``), behind the home's UI token."""

    service = msg.SERVICE

    def on_configure(self) -> None:
        self.live = LiveView()
        self.actions = Actions(self.bus, self.live.history)
        self.subscribe(sophia.PROGRESS, self._progress)
        self.subscribe(hcg.REJECTIONS, self.live.rejected)
        self.subscribe(hcg.CHANGES, self._changed)
        self.subscribe(talos.WORLD_STATES, self._world)
        self.subscribe(talos.WORLD_FRAMES, self.live.frame)
        port = self.config.ui.port
        self.web = DashboardServer(port, Guard(ui_token(self.config.home_path), port), self.live, self.actions)
        self.web.start()
        self.bus.executor.submit(self._read_world)
        log.info("dashboard on %s", self.config.ui.origin)

    def on_cleanup(self) -> None:
        web = getattr(self, "web", None)
        if web is not None:
            web.stop()

    def health_detail(self) -> dict[str, str]:
        return {"url": self.config.ui.origin}

    def _progress(self, event: sophia.Progress) -> None:
        self.live.progress(event)
        if event.stage == "received":
            self.bus.executor.submit(self._read_world)
        elif event.stage == "validated":  # the plan is in the HCG: its causal links and orderings
            self.bus.executor.submit(self._read_plan, event.plan_id, event.goal_id)

    def _changed(self, event: hcg.ChangeEvent) -> None:
        self.live.changed(event)
        if ENTITY in event.labels:  # a domain or a scene was loaded: draw its entities
            self.bus.executor.submit(self._read_world)

    def _world(self, sample: talos.WorldSample) -> None:
        if sample.source != "imagined":
            self.live.world_state(sample.state, sample.source)

    def _read_plan(self, plan_id: str, goal_id: str) -> None:
        try:
            reply = self.bus.call(sophia.EXPLAIN_STEP, sophia.ExplainStep(plan_id=plan_id, step=0))
        except LogosError as exc:
            log.warning("cannot read plan %s: %s", plan_id, exc)
            return
        self.live.plan_made(plan_id, goal_id, reply.plan)

    def _read_world(self) -> None:
        """The entities with their geometry (from the HCG) and the world as talos sees it now."""
        try:
            found = self.bus.call(hcg.GET_ENTITIES, hcg.GetEntities())
            self.live.scene_built([msgspec.to_builtins(e) for e in records.entities(found.nodes, found.rels)])
            observed = self.bus.call(talos.OBSERVE, talos.Observe())
            self.live.world_state(observed.state, "observed")
        except LogosError as exc:
            log.info("the world is not readable yet: %s", exc)


def main(argv: list[str] | None = None) -> int:
    return run_node(DashboardNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
