"""The one owner of the HCG's record layout: graph records <-> typed values, both ways.

Every service reads and writes the graph through these functions; none reads node properties by
their keys. One submodule per kind of value:

- `records.facts`: a fact <-> its State node (and a template <-> its StateTemplate node), the
  HAS_STATE ``current`` flag, moves of the current state;
- `records.entities`: the IS_A taxonomy, Concept views, Entity views with typed geometry;
- `records.schemas`: process schemas and the whole domain model (the one representation of
  schemas in the graph);
- `records.plans`: Plan nodes with their steps, states, PRECEDES orderings, status and ``goal_id``.

A record without the layout its kind needs raises `InvalidRecord` (a `BadRequest`) naming the
record and the property.
"""

from logos_shared.records._props import InvalidRecord
from logos_shared.records.entities import (
    ConceptView,
    EntityView,
    Ratings,
    Taxonomy,
    concept_records,
    concepts,
    entities,
    entity_records,
    entity_view,
    scope_of,
    uuids_by_name,
    words_of,
)
from logos_shared.records.facts import (
    WORLD,
    current_facts,
    fact_of,
    fact_properties,
    replacing_current,
    state_move,
    state_node,
    state_records,
    state_uuid,
)
from logos_shared.records.plans import (
    FailedIn,
    PlanHeader,
    StoredPlan,
    StoredStep,
    new_id,
    plan_change,
    plan_header,
    plan_headers,
    plan_node,
    status_change,
    step_node,
    step_uuid,
    stored_plan,
)
from logos_shared.records.schemas import domain_model, domain_uuids, model_change, schema_of, schema_records

__all__ = [
    "FailedIn", "WORLD", "ConceptView", "EntityView", "InvalidRecord", "PlanHeader", "Ratings", "StoredPlan",
    "StoredStep", "Taxonomy",
    "concept_records", "concepts", "current_facts", "domain_model", "domain_uuids", "entities", "entity_records",
    "entity_view", "fact_of", "fact_properties", "model_change", "new_id", "plan_change", "replacing_current", "plan_header",
    "plan_headers", "plan_node", "step_node", "schema_of", "scope_of", "schema_records", "state_move", "state_node", "state_records", "state_uuid",
    "status_change", "step_uuid", "stored_plan", "uuids_by_name", "words_of",
]
