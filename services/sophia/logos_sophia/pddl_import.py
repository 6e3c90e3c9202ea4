"""A PDDL domain and problem as HCG knowledge: concepts, entities, process schemas (with their ADL
formulas and conditional effects), axioms, cost-function values and current states.

Everything is written in its own scope (``pddl:<domain>/<problem>``), so an imported problem never
mixes with the agent's world or with another problem. Uuids are derived from the scope and names:
importing the same problem twice writes the same nodes, and importing a changed problem under the
same name replaces the scope's current facts. The layout is `logos_shared.records`'.
"""

from __future__ import annotations

from collections.abc import Iterable

from logos_shared import records
from logos_shared.domain import DomainModel, Goal
from logos_shared.errors import BadRequest
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange
from logos_shared.records.facts import owner_of
from logos_shared.records.schemas import scoped_uuid
from logos_sophia.planning import PddlUnsupported

MAX_OBJECTS = 5_000
MAX_FACTS = 10_000
"""Objects and initial facts of a problem that may be imported (each becomes a node of the HCG)."""


def scope_of(model: DomainModel, problem: str) -> str:
    return f"pddl:{model.name}/{problem}"


def import_change(model: DomainModel, goal: Goal, scope: str,
                  held: Iterable[Fact] = ()) -> tuple[GraphChange, dict[str, str]]:
    """The change that writes `model` into the HCG under `scope`, and the uuid of every entity and schema.

    `held` are the facts the scope holds now (an earlier import): those the model does not state any
    more stop being current.
    """
    for what, count, limit in (("objects", len(model.entities), MAX_OBJECTS),
                               ("initial facts", len(model.facts) + len(model.values), MAX_FACTS)):
        if count > limit:
            raise BadRequest(f"PDDL: the problem has {count} {what}; at most {limit} can be imported",
                             limit=f"max_{what.replace(' ', '_')}", max=limit)
    for schema in model.schemas:
        if not schema.causes and not schema.deletes and not schema.effects:
            raise PddlUnsupported(
                f"action {schema.name}",
                "it has no effect, and every process in the HCG CAUSES or DELETES at least one state")
    change, uuids = records.model_change(model, scope)
    stale = sorted(set(held) - set(model.facts))
    if not stale:
        return change, uuids
    uid = scoped_uuid(scope)
    owners = {owner_of(f): uid(f"entity:{owner_of(f)}") for f in stale} | uuids
    nodes, rels = records.state_records(stale, owners, current=False, scope=scope)
    return GraphChange(upsert_nodes=change.upsert_nodes + tuple(nodes),
                       upsert_rels=change.upsert_rels + tuple(rels)), uuids
