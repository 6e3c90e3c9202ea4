"""A PDDL domain and problem as HCG knowledge: concepts, entities, process schemas and current states.

Everything is written in its own scope (``pddl:<domain>/<problem>``), so an imported problem never
mixes with the agent's world or with another problem. Uuids are derived from the scope and names:
importing the same problem twice writes the same nodes. The layout is `logos_shared.records`'.
"""

from __future__ import annotations

from logos_shared import records
from logos_shared.domain import DomainModel, Goal
from logos_shared.graph import GraphChange
from logos_sophia.planning import PddlUnsupported


def scope_of(model: DomainModel, problem: str) -> str:
    return f"pddl:{model.name}/{problem}"


def import_change(model: DomainModel, goal: Goal, scope: str) -> tuple[GraphChange, dict[str, str]]:
    """The change that writes `model` into the HCG under `scope`, and the uuid of every entity and schema."""
    for schema in model.schemas:
        if not schema.causes and not schema.deletes:
            raise PddlUnsupported(
                f"action {schema.name}",
                "it has no effect, and every process in the HCG CAUSES or DELETES at least one state")
    return records.model_change(model, scope)
