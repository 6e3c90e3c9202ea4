"""The domain model: the typed, lifted description of what the agent can do and what holds now.

These are the values that cross the bus between the graph store (which owns the model) and the
planner (which reasons over it). They are plain frozen msgspec Structs; request/reply messages wrap
them elsewhere.

Vocabulary:

* A ``TypeDef`` names a type and its parent; types form a tree (``parent=None`` marks a root).
  An entity of type ``Block`` whose parent is ``Place`` can bind a parameter of type ``Place``.
* A ``Predicate`` declares a relation and the types of its arguments.
* A ``Schema`` is a lifted action: typed parameters, preconditions (``requires``, and
  ``requires_not`` for facts that must be false), effects (``causes`` adds facts, ``deletes``
  removes them), and binding constraints (``distinct`` parameter pairs must be bound to different
  entities, ``equal`` pairs to the same one). Facts inside a schema are templates over its
  parameters (``holding(?g, ?b)``); an argument without ``?`` is a constant entity name. When a
  fact is both deleted and caused, it holds afterwards (deletes apply first, as in PDDL).
* An ``Entity`` is a named object of a type; ``DomainModel.facts`` is the current state: the
  ground facts that hold (everything else is false).
* A ``Goal`` lists facts that must hold and facts that must not hold.

ADL (PDDL 2.2 level 1 with action costs) adds, beside those STRIPS fields:

* a ``Condition`` formula (``Atom``, ``Equals``, ``Not``, ``And``, ``Or``, ``Imply``, ``Exists``,
  ``Forall``): a schema's ``precondition`` holds together with its ``requires``/``requires_not``/
  ``distinct``/``equal``, and an ``Axiom`` derives its predicate where its condition holds;
* ``ConditionalEffect`` s: effects that apply, for every binding of their ``variables``, where their
  ``condition`` holds, nested as written;
* ``either`` types of a parameter (it binds an entity of any of them), a ``cost_function`` term
  whose value (``DomainModel.values``) adds to a schema's ``cost``, and ``action_costs`` (the
  domain's plans have a general cost, PDDL's ``total-cost``).
"""

from __future__ import annotations

from typing import Annotated

import msgspec

from logos_shared.facts import Fact

Name = Annotated[str, msgspec.Meta(min_length=1)]
"""A non-empty identifier (type, predicate, schema or entity name)."""

ParamName = Annotated[str, msgspec.Meta(min_length=2, pattern=r"^\?")]
"""A parameter name: ``?`` followed by at least one character, e.g. ``?b``."""


class TypeDef(msgspec.Struct, frozen=True):
    """A type and its parent type (``None`` for a root such as ``Object``)."""

    name: Name
    parent: str | None = None


class Parameter(msgspec.Struct, frozen=True):
    """A typed parameter of a schema or predicate, e.g. ``?b - Block``; with ``either``, of any
    of those types (``type`` is then their common root)."""

    name: ParamName
    type: Name
    either: tuple[Name, ...] = ()


class Predicate(msgspec.Struct, frozen=True):
    """A relation with typed arguments, e.g. ``holding(?g - Gripper, ?b - Block)``.

    Parameter names are informational only (they may repeat); arity and types matter.
    """

    name: Name
    parameters: tuple[Parameter, ...] = ()

    @property
    def arity(self) -> int:
        return len(self.parameters)


class Atom(msgspec.Struct, frozen=True, tag="atom"):
    """A predicate over parameters, variables or constants."""

    predicate: Name
    args: tuple[str, ...] = ()

    @property
    def fact(self) -> Fact:
        return Fact(self.predicate, self.args)


class Equals(msgspec.Struct, frozen=True, tag="eq"):
    """Two terms bound to the same entity."""

    left: Name
    right: Name


class Not(msgspec.Struct, frozen=True, tag="not"):
    operand: Condition


class And(msgspec.Struct, frozen=True, tag="and"):
    operands: tuple[Condition, ...] = ()


class Or(msgspec.Struct, frozen=True, tag="or"):
    operands: tuple[Condition, ...] = ()


class Imply(msgspec.Struct, frozen=True, tag="imply"):
    antecedent: Condition
    consequent: Condition


class Exists(msgspec.Struct, frozen=True, tag="exists"):
    variables: tuple[Parameter, ...]
    body: Condition


class Forall(msgspec.Struct, frozen=True, tag="forall"):
    variables: tuple[Parameter, ...]
    body: Condition


Condition = Atom | Equals | Not | And | Or | Imply | Exists | Forall
"""A first-order condition over the parameters (PDDL's goal descriptions)."""


class ConditionalEffect(msgspec.Struct, frozen=True):
    """For every binding of ``variables`` (a ``forall``) where ``condition`` holds (a ``when``):
    ``causes``, ``deletes`` and the nested ``effects``."""

    variables: tuple[Parameter, ...] = ()
    condition: Condition | None = None
    causes: tuple[Fact, ...] = ()
    deletes: tuple[Fact, ...] = ()
    effects: tuple[ConditionalEffect, ...] = ()


class Axiom(msgspec.Struct, frozen=True):
    """A derived predicate's rule: ``predicate(parameters)`` holds wherever ``condition`` does."""

    predicate: Name
    parameters: tuple[Parameter, ...] = ()
    condition: Condition = And()


class FunctionValue(msgspec.Struct, frozen=True):
    """The value of a cost function for ground arguments, e.g. ``road-length(a, b) = 5``."""

    function: Fact
    value: float


class Schema(msgspec.Struct, frozen=True):
    """A lifted action: what it needs, what it changes, and what it costs."""

    name: Name
    parameters: tuple[Parameter, ...] = ()
    requires: tuple[Fact, ...] = ()
    """Facts that must hold before the action (templates over the parameters)."""
    requires_not: tuple[Fact, ...] = ()
    """Facts that must not hold before the action (negative preconditions)."""
    causes: tuple[Fact, ...] = ()
    """Facts the action makes true (add effects)."""
    deletes: tuple[Fact, ...] = ()
    """Facts the action makes false (delete effects)."""
    distinct: tuple[tuple[str, str], ...] = ()
    """Pairs (parameter or constant) that must be bound to different entities."""
    equal: tuple[tuple[str, str], ...] = ()
    """Pairs (parameter or constant) that must be bound to the same entity."""
    cost: Annotated[float, msgspec.Meta(ge=0)] = 1.0
    description: str = ""
    precondition: Condition | None = None
    """What must hold beyond the literals above (ADL)."""
    effects: tuple[ConditionalEffect, ...] = ()
    """Conditional and quantified effects (ADL)."""
    cost_function: Fact | None = None
    """A cost function term over the parameters whose value adds to ``cost``."""
    variant_of: str = ""
    """The schema this one is a physical variant of (the same effects at another speed or force), if any."""

    @property
    def family(self) -> str:
        """The schema whose variants this one and its siblings are (itself when it is no variant)."""
        return self.variant_of or self.name

    @property
    def is_strips(self) -> bool:
        """Whether the schema is a conjunction of literals with unconditional effects and a fixed cost."""
        return (self.precondition is None and not self.effects and self.cost_function is None
                and not any(p.either for p in self.parameters))


class Entity(msgspec.Struct, frozen=True):
    """A named object of the world, e.g. ``red_block`` of type ``Block``."""

    name: Name
    type: Name


class DomainModel(msgspec.Struct, frozen=True):
    """Types, predicates, schemas, entities and the current state (ground facts that hold)."""

    name: Name
    types: tuple[TypeDef, ...] = ()
    predicates: tuple[Predicate, ...] = ()
    schemas: tuple[Schema, ...] = ()
    entities: tuple[Entity, ...] = ()
    facts: tuple[Fact, ...] = ()
    axioms: tuple[Axiom, ...] = ()
    values: tuple[FunctionValue, ...] = ()
    action_costs: bool = False

    @property
    def is_strips(self) -> bool:
        """Whether every schema is STRIPS and nothing is derived or costed by functions."""
        return not self.axioms and not self.action_costs and all(s.is_strips for s in self.schemas)


class Goal(msgspec.Struct, frozen=True):
    """Ground facts that must hold (``facts``) and must not hold (``facts_not``) at the end."""

    facts: tuple[Fact, ...] = ()
    facts_not: tuple[Fact, ...] = ()

    @classmethod
    def parse(cls, text: str) -> Goal:
        """A formal goal: facts separated by ';' or ' and ', each ``pred(a, b)``; ``not pred(...)`` negates.

        Raises ``ValueError`` on a part that is not a fact, or on no fact at all."""
        facts, negated = [], []
        for part in text.replace(" and ", ";").split(";"):
            part = part.strip()
            if not part:
                continue
            if part.startswith("not "):
                negated.append(Fact.parse(part[4:]))
            else:
                facts.append(Fact.parse(part))
        if not facts and not negated:
            raise ValueError(f"no fact in goal {text!r}")
        return cls(facts=tuple(facts), facts_not=tuple(negated))

    def __str__(self) -> str:
        return "; ".join([*map(str, self.facts), *(f"not {f}" for f in self.facts_not)])
