"""The validator process: stateless SHACL validation of proposed graph changes and plans."""

from __future__ import annotations

import sys

from logos_shared.node import Node, run_node


class ValidatorNode(Node):
    """Validates proposed changes of the Hybrid Causal Graph against the ontology's shapes."""

    service = "validator"


def main() -> int:
    return run_node(ValidatorNode)


if __name__ == "__main__":
    sys.exit(main())
