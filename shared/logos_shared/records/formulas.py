"""ADL in the graph: condition formulas, conditional effects, axioms and cost-function values.

- a ``Condition`` is a tree: an `Atom` is a StateTemplate node; every other connective is a Formula
  node (``connective``: ``and``, ``or``, ``not``, ``imply``, ``exists``, ``forall``, ``eq``) with
  OPERAND to its operands (``position`` on the relationship keeps their order), IF and THEN to the
  two sides of an ``imply``, BINDS to the Parameter nodes of a quantifier's variables (``index``,
  IS_A their types) and, for ``eq``, the two terms in ``args``;
- a schema's ``precondition`` hangs from it by PRECONDITION;
- CAUSES / DELETES carry the ``position`` of their fact in the effect's lists;
- a `ConditionalEffect` is a ConditionalEffect node, reached by HAS_EFFECT (with ``position``) from
  its schema or the effect it is nested in, with BINDS to its ``forall`` variables, WHEN to its
  condition, and CAUSES / DELETES to its StateTemplates;
- an `Axiom` is an Axiom node (``name``: its predicate; ``index``: its place among the domain's
  rules) with HAS_PARAMETER, DERIVES to the template of its head and WHEN to its condition;
- a `FunctionValue` is a FunctionValue node (``predicate``, ``args``, ``value``).

A parameter typed ``(either a b)`` IS_A each of its types.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable

from logos_shared.domain import (
    And,
    Atom,
    Axiom,
    Condition,
    ConditionalEffect,
    Equals,
    Exists,
    Forall,
    FunctionValue,
    Imply,
    Not,
    Or,
    Parameter,
)
from logos_shared.facts import Fact
from logos_shared.graph import NodeRecord, PropertyValue, RelRecord
from logos_shared.records._props import InvalidRecord, Props
from logos_shared.records.entities import IS_A, Taxonomy, concept_uuid
from logos_shared.records.facts import POSITION, TEMPLATE, fact_of, fact_properties, template_node

FORMULA = "Formula"
EFFECT = "ConditionalEffect"
AXIOM = "Axiom"
FUNCTION_VALUE = "FunctionValue"
PARAMETER = "Parameter"
HAS_PARAMETER = "HAS_PARAMETER"
PRECONDITION = "PRECONDITION"
OPERAND = "OPERAND"
IF, THEN = "IF", "THEN"
BINDS = "BINDS"
WHEN = "WHEN"
HAS_EFFECT = "HAS_EFFECT"
DERIVES = "DERIVES"

#: Relationship types of the ADL layout (what a domain subgraph holds beside the STRIPS one).
RELATIONSHIPS = (PRECONDITION, OPERAND, IF, THEN, BINDS, WHEN, HAS_EFFECT, DERIVES)
LABELS = (FORMULA, EFFECT, AXIOM, FUNCTION_VALUE)

_CONNECTIVES = {And: "and", Or: "or", Not: "not", Imply: "imply", Exists: "exists", Forall: "forall", Equals: "eq"}


class Writer:
    """Records of the ADL parts of one schema or axiom; ``key`` names the owner for stable uuids."""

    def __init__(self, uid: Callable[[str], str], concepts: dict[str, str], key: str, template_key: str,
                 scope: str) -> None:
        self.uid, self.concepts, self.key, self.template_key = uid, concepts, key, template_key
        self.scoped: dict[str, PropertyValue] = {"scope": scope} if scope else {}
        self.scope = scope
        self.nodes: list[NodeRecord] = []
        self.rels: list[RelRecord] = []

    def template(self, fact: Fact) -> str:
        tid = self.uid(f"template:{self.template_key}:{fact}")
        self.nodes.append(template_node(tid, fact, self.scope))
        return tid

    def parameters(self, owner: str, rel: str, params: tuple[Parameter, ...], path: str) -> None:
        for i, param in enumerate(params):
            pid = self.uid(f"{path}/var:{param.name}")
            self.nodes.append(NodeRecord(pid, (PARAMETER,), {"name": param.name, "index": i, **self.scoped}))
            self.rels.append(RelRecord(rel, owner, pid))
            for kind in param.either or (param.type,):
                self.rels.append(RelRecord(IS_A, pid, concept_uuid(self.concepts, kind, f"{self.key} {param.name}")))

    def condition(self, c: Condition, path: str) -> str:
        """The uuid of the node standing for ``c`` (written with everything below it)."""
        if isinstance(c, Atom):
            return self.template(c.fact)
        fid = self.uid(f"{self.key}/{path}")
        props: dict[str, PropertyValue] = {"connective": _CONNECTIVES[type(c)], **self.scoped}
        match c:
            case Equals(left=a, right=b):
                props["args"] = [a, b]
            case Not(operand=x):
                self._operand(fid, OPERAND, x, f"{path}/0", 0)
            case And(operands=xs) | Or(operands=xs):
                for i, x in enumerate(xs):
                    self._operand(fid, OPERAND, x, f"{path}/{i}", i)
            case Imply(antecedent=a, consequent=b):
                self.rels.append(RelRecord(IF, fid, self.condition(a, f"{path}/if")))
                self.rels.append(RelRecord(THEN, fid, self.condition(b, f"{path}/then")))
            case Exists(variables=vs, body=b) | Forall(variables=vs, body=b):
                self.parameters(fid, BINDS, vs, f"{self.key}/{path}")
                self._operand(fid, OPERAND, b, f"{path}/0", 0)
        self.nodes.append(NodeRecord(fid, (FORMULA,), props))
        return fid

    def _operand(self, start: str, rel: str, c: Condition, path: str, position: int) -> None:
        self.rels.append(RelRecord(rel, start, self.condition(c, path), {POSITION: position}))

    def effect(self, owner: str, e: ConditionalEffect, path: str, position: int) -> None:
        eid = self.uid(f"{self.key}/{path}")
        self.nodes.append(NodeRecord(eid, (EFFECT,), dict(self.scoped)))
        self.rels.append(RelRecord(HAS_EFFECT, owner, eid, {POSITION: position}))
        self.parameters(eid, BINDS, e.variables, f"{self.key}/{path}")
        if e.condition is not None:
            self.rels.append(RelRecord(WHEN, eid, self.condition(e.condition, f"{path}/when")))
        for rel, facts in (("CAUSES", e.causes), ("DELETES", e.deletes)):
            self.rels += [RelRecord(rel, eid, self.template(f), {POSITION: i}) for i, f in enumerate(facts)]
        for i, nested in enumerate(e.effects):
            self.effect(eid, nested, f"{path}/{i}", i)


def axiom_records(axiom: Axiom, index: int, uid: Callable[[str], str], concepts: dict[str, str],
                  scope: str = "") -> tuple[list[NodeRecord], list[RelRecord]]:
    """The Axiom node of a derived predicate's rule (the domain's rule number ``index``), its
    Parameters, head template and condition."""
    head = Fact(axiom.predicate, tuple(p.name for p in axiom.parameters))
    key = f"axiom:{index}"
    writer = Writer(uid, concepts, key, key, scope)
    aid = uid(key)
    writer.nodes.append(NodeRecord(aid, (AXIOM,), {"name": axiom.predicate, "index": index, **writer.scoped}))
    writer.parameters(aid, HAS_PARAMETER, axiom.parameters, key)
    writer.rels.append(RelRecord(DERIVES, aid, writer.template(head)))
    writer.rels.append(RelRecord(WHEN, aid, writer.condition(axiom.condition, "when")))
    return writer.nodes, writer.rels


def value_node(value: FunctionValue, uid: Callable[[str], str], scope: str = "") -> NodeRecord:
    props = fact_properties(value.function, scope)
    del props["name"]  # thousands of values: not embedded for search
    return NodeRecord(uid(f"value:{value.function}"), (FUNCTION_VALUE,), {**props, "value": float(value.value)})


# ------------------------------------------------------------------------------------------ reading
class Reader:
    """Reads the ADL layout from indexed records."""

    def __init__(self, by_uuid: dict[str, NodeRecord], rels: list[RelRecord], taxonomy: Taxonomy) -> None:
        self.by_uuid = by_uuid
        self.taxonomy = taxonomy
        self.out: dict[tuple[str, str], list[RelRecord]] = defaultdict(list)
        for rel in rels:
            if rel.end in by_uuid:
                self.out[(rel.type, rel.start)].append(rel)

    def targets(self, rel: str, start: str) -> list[NodeRecord]:
        ordered = sorted(self.out[(rel, start)], key=lambda r: (r.properties.get(POSITION, 0), r.end))
        return [self.by_uuid[r.end] for r in ordered]

    def facts(self, rel: str, start: str) -> tuple[Fact, ...]:
        """The templates ``rel`` leads to from ``start``, in their ``position`` order (else sorted)."""
        placed = [(r.properties.get(POSITION, 0), fact_of(self.by_uuid[r.end])) for r in self.out[(rel, start)]]
        return tuple(f for _, f in sorted(placed))

    def one(self, rel: str, start: str, who: str) -> NodeRecord:
        found = self.targets(rel, start)
        if len(found) != 1:
            raise InvalidRecord(who, rel, f"expected exactly one, found {len(found)}")
        return found[0]

    def parameters(self, rel: str, start: str, who: str) -> tuple[Parameter, ...]:
        params = []
        for node in self.targets(rel, start):
            p = Props(node)
            kinds = self.taxonomy.direct(node.uuid)
            if not kinds:
                raise InvalidRecord(who, rel, f"parameter {p.text('name')} has no type (IS_A)")
            if len(kinds) == 1:
                param = Parameter(p.text("name"), kinds[0])
            else:
                root = self.taxonomy.levels(node.uuid)[-1][0]
                param = Parameter(p.text("name"), root, either=kinds)
            params.append((p.integer("index", 0), param))
        return tuple(p for _, p in sorted(params, key=lambda ip: ip[0]))

    def condition(self, node: NodeRecord) -> Condition:
        if TEMPLATE in node.labels:
            fact = fact_of(node)
            return Atom(fact.predicate, fact.args)
        props = Props(node)
        connective = props.text("connective")
        who = f"formula {node.uuid}"
        operands = [self.condition(x) for x in self.targets(OPERAND, node.uuid)]
        if connective in ("and", "or"):
            return (And if connective == "and" else Or)(tuple(operands))
        if connective == "eq":
            args = props.texts("args")
            if len(args) != 2:
                raise props.fail("args", "an equality has two terms")
            return Equals(*args)
        if connective == "imply":
            return Imply(self.condition(self.one(IF, node.uuid, who)), self.condition(self.one(THEN, node.uuid, who)))
        if len(operands) != 1:
            raise InvalidRecord(who, OPERAND, f"{connective!r} has one operand, found {len(operands)}")
        if connective == "not":
            return Not(operands[0])
        if connective in ("exists", "forall"):
            return (Exists if connective == "exists" else Forall)(self.parameters(BINDS, node.uuid, who), operands[0])
        raise props.fail("connective", f"{connective!r} is not a connective")

    def effect(self, node: NodeRecord) -> ConditionalEffect:
        who = f"effect {node.uuid}"
        when = self.targets(WHEN, node.uuid)
        return ConditionalEffect(
            variables=self.parameters(BINDS, node.uuid, who),
            condition=self.condition(when[0]) if when else None,
            causes=self.facts("CAUSES", node.uuid),
            deletes=self.facts("DELETES", node.uuid),
            effects=tuple(self.effect(e) for e in self.targets(HAS_EFFECT, node.uuid)),
        )

    def axiom(self, node: NodeRecord) -> tuple[int, Axiom]:
        """An Axiom node's index and rule."""
        props = Props(node)
        who = props.text("name")
        head = fact_of(self.one(DERIVES, node.uuid, who))
        return props.integer("index", 0), Axiom(head.predicate, self.parameters(HAS_PARAMETER, node.uuid, who),
                                                self.condition(self.one(WHEN, node.uuid, who)))


def value_of(node: NodeRecord) -> FunctionValue:
    return FunctionValue(fact_of(node), Props(node).number("value"))


def atoms(c: Condition | None):
    """Every atom of a condition (to type the predicates it uses)."""
    match c:
        case Atom():
            yield c.fact
        case Not(operand=x):
            yield from atoms(x)
        case And(operands=xs) | Or(operands=xs):
            for x in xs:
                yield from atoms(x)
        case Imply(antecedent=a, consequent=b):
            yield from atoms(a)
            yield from atoms(b)
        case Exists(body=b) | Forall(body=b):
            yield from atoms(b)


def effect_facts(e: ConditionalEffect):
    yield from atoms(e.condition)
    yield from e.causes
    yield from e.deletes
    for nested in e.effects:
        yield from effect_facts(nested)
