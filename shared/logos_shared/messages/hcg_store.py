"""Requests, replies and events of hcg-store, the sole owner of Neo4j and Milvus."""

from __future__ import annotations

from typing import Annotated

import msgspec

from logos_shared.domain import DomainModel
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, Label, NodeRecord, RelRecord, Uuid, Violation
from logos_shared.messages.base import Endpoint, Message, Topic, health_endpoint

SERVICE = "hcg-store"


# reads ---------------------------------------------------------------------------------------
class GetNode(Message, tag="get_node"):
    uuid: Uuid


class NodeReply(Message, tag="node"):
    node: NodeRecord


class GetNeighbourhood(Message, tag="get_neighbourhood"):
    uuid: Uuid
    depth: Annotated[int, msgspec.Meta(ge=1, le=4)] = 1


class Subgraph(Message, tag="subgraph"):
    nodes: tuple[NodeRecord, ...]
    rels: tuple[RelRecord, ...] = ()


class FindCauses(Message, tag="find_causes"):
    """Process schemas with a CAUSES template that matches `state` (ground or a template)."""

    state: Fact


class Processes(Message, tag="processes"):
    processes: tuple[NodeRecord, ...]


class GetRequirements(Message, tag="get_requirements"):
    """The REQUIRES templates of a process (schema or grounded step), by uuid."""

    process: Uuid


class Facts(Message, tag="facts"):
    facts: tuple[Fact, ...]


Scope = Annotated[str, msgspec.Meta(max_length=200)]
"""Which body of knowledge: empty for the agent's own world, e.g. ``pddl:blocks/probBLOCKS-4-0``."""


class GetCurrentState(Message, tag="get_current_state"):
    """The current states of one entity (by name), or of every entity when `entity` is empty."""

    entity: str = ""
    scope: Scope = ""


class GetDomainModel(Message, tag="get_domain_model"):
    """Schemas, entities and current states of one scope in one call, for the planner."""

    scope: Scope = ""


class DomainModelReply(Message, tag="domain_model"):
    model: DomainModel
    revision: str
    """The id of the last commit the model reflects."""
    uuids: dict[str, str] = {}
    """Node uuid of every entity and schema of the model, by name."""


class GetEntities(Message, tag="get_entities"):
    """Every Entity with its properties (geometry, colour, mass …), IS_A links and their Concepts."""

    scope: Scope = ""


class GetConcepts(Message, tag="get_concepts"):
    """Every Concept of a scope (the whole taxonomy, with synonyms and descriptions) and the IS_A links
    among them."""

    scope: Scope = ""


class GetPlan(Message, tag="get_plan"):
    plan: Uuid


class ListPlans(Message, tag="list_plans"):
    """Every Plan node (without its steps), newest first."""


MAX_QUERY_TIMEOUT_S = 120.0
MAX_QUERY_REPLY_BYTES = 4_000_000


class Query(Message, tag="query"):
    """A read-only Cypher query, for inspection: only read clauses, in a read transaction that Neo4j
    stops after ``timeout_s`` (call with a bus timeout a little longer)."""

    cypher: Annotated[str, msgspec.Meta(min_length=1, max_length=10_000)]
    parameters: dict[str, str | int | float | bool] = {}
    limit: Annotated[int, msgspec.Meta(ge=1, le=10_000)] = 200
    timeout_s: Annotated[float, msgspec.Meta(gt=0, le=MAX_QUERY_TIMEOUT_S)] = 10.0


class QueryResult(Message, tag="query_result"):
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    """Each value as JSON text."""
    truncated: bool = False


# semantic search -----------------------------------------------------------------------------
class WorldScope(msgspec.Struct, frozen=True, tag_field="kind", tag="world"):
    """The agent's own world: nodes without a scope."""


class PddlScope(msgspec.Struct, frozen=True, tag_field="kind", tag="pddl"):
    """One imported PDDL problem."""

    name: Annotated[str, msgspec.Meta(pattern=r"^pddl:[A-Za-z0-9_.+/-]+$", max_length=200)]
    """As written on its nodes, e.g. ``pddl:blocks/probBLOCKS-4-0``."""


class AllScopes(msgspec.Struct, frozen=True, tag_field="kind", tag="all"):
    """Every scope: the world and every import."""


SearchScope = WorldScope | PddlScope | AllScopes


class Search(Message, tag="search"):
    text: Annotated[str, msgspec.Meta(min_length=1, max_length=1000)]
    limit: Annotated[int, msgspec.Meta(ge=1, le=100)] = 5
    labels: tuple[Label, ...] = ()
    """Only nodes with one of these labels or a subclass of one (all nodes when empty)."""
    scope: SearchScope = WorldScope()
    """Where to search: the agent's world unless told otherwise."""


class SearchHit(msgspec.Struct, frozen=True):
    uuid: str
    name: str
    labels: tuple[str, ...]
    """The node's labels with their superclasses."""
    score: float
    """Cosine similarity to the text."""
    scope: str = ""
    """Empty for the agent's world."""


class SearchReply(Message, tag="search_reply"):
    hits: tuple[SearchHit, ...]


class Resync(Message, tag="resync"):
    """Make Milvus agree with Neo4j: embed missing nodes, drop stale embeddings."""


class ResyncReply(Message, tag="resync_reply"):
    embedded: int
    removed: int
    total: int


# writes --------------------------------------------------------------------------------------
class Commit(Message, tag="commit"):
    change: GraphChange
    reason: str = ""


class Committed(Message, tag="committed"):
    change_id: str
    nodes_written: int
    rels_written: int
    nodes_deleted: int
    rels_deleted: int


class Rejected(Message, tag="rejected"):
    """The change was not applied; nothing was written. Every violation is listed."""

    violations: tuple[Violation, ...]


class ChangeEvent(Message, tag="change_event"):
    """Published after every commit."""

    change_id: str
    upserted: tuple[str, ...]
    deleted: tuple[str, ...]
    labels: tuple[str, ...]
    reason: str = ""


class ChangeRejected(Message, tag="change_rejected"):
    """Published after every commit the validator refused (nothing was written): what was proposed
    and each violation, so a watcher sees validation failures as they happen."""

    violations: tuple[Violation, ...]
    reason: str = ""
    nodes: int = 0
    """Nodes the refused change would have written."""
    rels: int = 0


HEALTH = health_endpoint(SERVICE)
GET_NODE = Endpoint(SERVICE, "get_node", GetNode, NodeReply)
GET_NEIGHBOURHOOD = Endpoint(SERVICE, "get_neighbourhood", GetNeighbourhood, Subgraph)
FIND_CAUSES = Endpoint(SERVICE, "find_causes", FindCauses, Processes)
GET_REQUIREMENTS = Endpoint(SERVICE, "get_requirements", GetRequirements, Facts)
GET_CURRENT_STATE = Endpoint(SERVICE, "get_current_state", GetCurrentState, Facts)
GET_DOMAIN_MODEL = Endpoint(SERVICE, "get_domain_model", GetDomainModel, DomainModelReply)
GET_ENTITIES = Endpoint(SERVICE, "get_entities", GetEntities, Subgraph)
GET_CONCEPTS = Endpoint(SERVICE, "get_concepts", GetConcepts, Subgraph)
GET_PLAN = Endpoint(SERVICE, "get_plan", GetPlan, Subgraph)
LIST_PLANS = Endpoint(SERVICE, "list_plans", ListPlans, Subgraph)
QUERY = Endpoint(SERVICE, "query", Query, QueryResult)
SEARCH = Endpoint(SERVICE, "search", Search, SearchReply)
RESYNC = Endpoint(SERVICE, "resync", Resync, ResyncReply)
COMMIT = Endpoint(SERVICE, "commit", Commit, Committed | Rejected)

CHANGES = Topic("hcg/changes", ChangeEvent)
REJECTIONS = Topic("hcg/rejections", ChangeRejected)

Request = (
    GetNode | GetNeighbourhood | FindCauses | GetRequirements | GetCurrentState | GetDomainModel | GetEntities
    | GetConcepts | GetPlan | ListPlans | Query
    | Search | Resync | Commit
)

ENDPOINTS = (
    HEALTH, GET_NODE, GET_NEIGHBOURHOOD, FIND_CAUSES, GET_REQUIREMENTS, GET_CURRENT_STATE, GET_DOMAIN_MODEL,
    GET_ENTITIES, GET_CONCEPTS, GET_PLAN, LIST_PLANS, QUERY, SEARCH, RESYNC, COMMIT,
)
TOPICS = (CHANGES, REJECTIONS)
