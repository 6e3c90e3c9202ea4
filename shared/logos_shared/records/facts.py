"""Facts as State and StateTemplate nodes.

A ground fact has exactly one State node (`state_uuid`, derived from the fact and its scope), owned
through HAS_STATE by the entity of its first argument (the `WORLD` entity for a fact without any);
which states hold now is the ``current`` flag of those HAS_STATE relationships. A schema's template
(``holding(?g, ?b)``) is a StateTemplate node with the same properties.
"""

from __future__ import annotations

import uuid as uuid_mod
from collections.abc import Iterable, Mapping

from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, NodeRecord, PropertyValue, RelRecord
from logos_shared.records._props import InvalidRecord, Props

STATE = "State"
TEMPLATE = "StateTemplate"
HAS_STATE = "HAS_STATE"

STATE_UUID_NAMESPACE = uuid_mod.UUID("5b0f3c1e-2a4d-4e8f-9c6b-7d1a2e3f4b5c")

POSITION = "position"
"""On a relationship: the place of its end among its siblings (a fact among a schema's preconditions
or effects, or among an imported problem's initial facts), from 0."""

WORLD = "_world"
"""The entity that owns facts without arguments (PDDL's ``(handempty)``) in an imported scope."""


def state_uuid(fact: Fact, scope: str = "") -> str:
    """The uuid of the State node of a ground fact: one node per fact (and scope), whoever writes it."""
    return str(uuid_mod.uuid5(STATE_UUID_NAMESPACE, f"{scope}/{fact}" if scope else str(fact)))


def fact_properties(fact: Fact, scope: str = "") -> dict[str, PropertyValue]:
    """The properties of a State / StateTemplate node: predicate, args, a readable name (and scope)."""
    props: dict[str, PropertyValue] = {"name": str(fact), "predicate": fact.predicate, "args": list(fact.args)}
    if scope:
        props["scope"] = scope
    return props


def fact_of(node: NodeRecord) -> Fact:
    """The fact (or template) a State / StateTemplate node stands for."""
    props = Props(node)
    predicate = props.text("predicate")
    if not predicate:
        raise props.fail("predicate", "must not be empty")
    return Fact(predicate, props.texts("args"))


def state_node(fact: Fact, scope: str = "") -> NodeRecord:
    return NodeRecord(state_uuid(fact, scope), (STATE,), fact_properties(fact, scope))


def template_node(uuid: str, template: Fact, scope: str = "") -> NodeRecord:
    return NodeRecord(uuid, (TEMPLATE,), fact_properties(template, scope))


def owner_of(fact: Fact) -> str:
    """The name of the entity that owns a fact's State node."""
    return fact.args[0] if fact.args else WORLD


def state_records(facts: Iterable[Fact], uuids: Mapping[str, str], current: bool | None,
                  scope: str = "", ordered: bool = False) -> tuple[list[NodeRecord], list[RelRecord]]:
    """State nodes for facts, each with its owner's HAS_STATE (``current`` set unless None; with
    ``ordered``, the fact's place in ``facts`` as the relationship's ``position``)."""
    nodes, rels = [], []
    for i, fact in enumerate(facts):
        owner = uuids.get(owner_of(fact))
        if owner is None:
            raise InvalidRecord(owner_of(fact), HAS_STATE, f"no entity of that name owns the state {fact}")
        node = state_node(fact, scope)
        nodes.append(node)
        if current is not None:
            props: dict[str, PropertyValue] = {"current": current, **({POSITION: i} if ordered else {})}
            rels.append(RelRecord(HAS_STATE, owner, node.uuid, props))
    return nodes, rels


def state_move(before: Iterable[Fact], after: Iterable[Fact], uuids: Mapping[str, str],
               scope: str = "") -> GraphChange:
    """HAS_STATE current moves from the facts that no longer hold to the facts that hold now."""
    before, after = set(before), set(after)
    new_nodes, new_rels = state_records(sorted(after - before), uuids, current=True, scope=scope)
    _, old_rels = state_records(sorted(before - after), uuids, current=False, scope=scope)
    return GraphChange(upsert_nodes=tuple(new_nodes), upsert_rels=tuple(new_rels + old_rels))


def replacing_current(change: GraphChange, before: Iterable[Fact], uuids: Mapping[str, str]) -> GraphChange:
    """``change`` (a domain or scene that marks its states current) with every other state of ``before``
    (the facts current until now) marked not current: what holds afterwards is what ``change`` says."""
    stale = sorted(set(before) - set(current_facts(change.upsert_nodes, change.upsert_rels)))
    _, rels = state_records(stale, uuids, current=False)
    return GraphChange(upsert_nodes=change.upsert_nodes, upsert_rels=change.upsert_rels + tuple(rels),
                       delete_nodes=change.delete_nodes, delete_rels=change.delete_rels)


def is_current(rel: RelRecord) -> bool:
    """A HAS_STATE relationship that marks a state holding now."""
    return rel.type == HAS_STATE and rel.properties.get("current") is True


def current_facts(nodes: Iterable[NodeRecord], rels: Iterable[RelRecord]) -> tuple[Fact, ...]:
    """The facts whose State node among ``nodes`` is marked current by one of ``rels``, in the order of
    their ``position`` (an imported problem's), else sorted."""
    by_uuid = {n.uuid: n for n in nodes}
    held = {fact_of(by_uuid[r.end]): r.properties.get(POSITION, 0) for r in rels if is_current(r) and r.end in by_uuid}
    return tuple(sorted(held, key=lambda f: (held[f], f)))
