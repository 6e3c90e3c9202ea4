"""The allow-list check: a change may only use the labels, relationship types and properties that the
core ontology declares (``logos:neo4jLabel``, ``logos:neo4jType``, ``logos:neo4jProperty``)."""

from __future__ import annotations

from logos_shared.graph import GraphChange, Neighbourhood, RelRecord, Violation
from logos_shared.ontology import Ontology

ALLOW_LIST = "AllowList"
KIND_CHANGE = "KindChange"


def _rel_violations(rel: RelRecord, onto: Ontology, check_properties: bool) -> list[Violation]:
    out: list[Violation] = []
    if rel.type not in onto.rel_types:
        out.append(Violation(
            focus_node=rel.start, path=rel.type, shape=ALLOW_LIST, value=rel.type,
            message=f"relationship type {rel.type!r} is not in the allow-list ({', '.join(sorted(onto.rel_types))})",
        ))
        return out
    if check_properties:
        allowed = onto.rel_properties.get(rel.type, {})
        for name in rel.properties:
            if name not in allowed:
                out.append(Violation(
                    focus_node=rel.start, path=f"{rel.type}.{name}", shape=ALLOW_LIST, value=name,
                    message=f"property {name!r} is not allowed on a {rel.type} relationship",
                ))
    return out


def check_allow_list(change: GraphChange, onto: Ontology) -> list[Violation]:
    """Violations for every label, relationship type or property of ``change`` the ontology does not allow."""
    out: list[Violation] = []
    for node in change.upsert_nodes:
        if not node.labels:
            out.append(Violation(focus_node=node.uuid, path=None, shape=ALLOW_LIST,
                                 message="a node must have at least one label"))
        unknown = [label for label in node.labels if label not in onto.labels]
        for label in unknown:
            out.append(Violation(
                focus_node=node.uuid, path=None, shape=ALLOW_LIST, value=label,
                message=f"label {label!r} is not in the allow-list ({', '.join(sorted(onto.labels))})",
            ))
        known = [label for label in node.labels if label in onto.labels]
        for name, value in node.properties.items():
            if name == "uuid":
                if value != node.uuid:
                    out.append(Violation(
                        focus_node=node.uuid, path="uuid", shape=ALLOW_LIST, value=str(value),
                        message="property uuid differs from the record's uuid",
                    ))
                continue
            if name not in onto.node_properties:
                out.append(Violation(
                    focus_node=node.uuid, path=name, shape=ALLOW_LIST, value=name,
                    message=f"property {name!r} is not in the allow-list",
                ))
            elif known and not onto.property_allowed_on(name, known):
                allowed = ", ".join(sorted(onto.node_properties[name].allowed_on))
                out.append(Violation(
                    focus_node=node.uuid, path=name, shape=ALLOW_LIST, value=name,
                    message=f"property {name!r} is not allowed on a node labelled {', '.join(known)} (only on {allowed})",
                ))
    for rel in change.upsert_rels:
        out.extend(_rel_violations(rel, onto, check_properties=True))
    for rel in change.delete_rels:
        out.extend(_rel_violations(rel, onto, check_properties=False))
    return out


def check_kinds_kept(change: GraphChange, neighbourhood: Neighbourhood, onto: Ontology) -> list[Violation]:
    """Violations for every upserted node whose ontology kind (its labels with their superclasses)
    differs from the committed node's: an Entity does not become a Concept by relabelling."""
    committed = {n.uuid: n for n in neighbourhood.nodes}
    out: list[Violation] = []
    for node in change.upsert_nodes:
        before = committed.get(node.uuid)
        if before is None:
            continue
        old, new = onto.label_closure(before.labels), onto.label_closure(node.labels)
        if set(old) != set(new):
            out.append(Violation(
                focus_node=node.uuid, path=None, shape=KIND_CHANGE, value=", ".join(node.labels),
                message=f"a {'/'.join(before.labels)} node cannot become {'/'.join(node.labels)}: "
                        "delete it and create a new node",
            ))
    return out
