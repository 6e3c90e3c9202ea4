"""The validator process: stateless SHACL validation of proposed graph changes and plans."""

from __future__ import annotations

import sys

from logos_shared.messages import validator as msg
from logos_shared.node import Node, run_node
from logos_validator.workers import WorkerPool


class ValidatorNode(Node):
    """Validates proposed changes of the Hybrid Causal Graph against the ontology's shapes."""

    service = msg.SERVICE

    def on_configure(self) -> None:
        # the workers are ready (shapes parsed and compiled) before presence is announced
        self.pool = WorkerPool(self.config.validator)
        self.serve(msg.VALIDATE_CHANGE, lambda r: msg.Validation(report=self.pool.validate(r)))
        self.serve(msg.VALIDATE_PLAN, lambda r: msg.Validation(report=self.pool.validate(r)))

    def on_cleanup(self) -> None:
        pool = getattr(self, "pool", None)
        if pool is not None:
            pool.close()

    def health_detail(self) -> dict[str, str]:
        pool = self.pool
        return {"workers": ",".join(map(str, pool.worker_pids())), "idle": str(pool.idle()),
                "stopped_past_bounds": str(pool.stopped_past_bounds),
                "time_limit_s": f"{pool.config.time_limit_s:g}", "memory_limit_mb": str(pool.config.memory_limit_mb)}


def main() -> int:
    return run_node(ValidatorNode)


if __name__ == "__main__":
    sys.exit(main())
