"""The validator process: stateless SHACL validation of proposed graph changes and plans."""

from __future__ import annotations

import sys

from logos_shared.messages import validator as msg
from logos_shared.node import Node, run_node
from logos_shared.ontology import default_domain_path
from logos_validator.engine import ShapeValidator


class ValidatorNode(Node):
    """Validates proposed changes of the Hybrid Causal Graph against the ontology's shapes."""

    service = msg.SERVICE

    def on_configure(self) -> None:
        shapes = ShapeValidator()
        # the first validation compiles the shapes' SPARQL queries: do it before announcing presence
        shapes.validate_domain(default_domain_path())
        self.serve(msg.VALIDATE_CHANGE, lambda r: msg.Validation(report=shapes.validate(r.change, r.neighbourhood)))
        self.serve(msg.VALIDATE_PLAN,
                   lambda r: msg.Validation(report=shapes.validate_plan(r.nodes, r.rels, r.context)))


def main() -> int:
    return run_node(ValidatorNode)


if __name__ == "__main__":
    sys.exit(main())
