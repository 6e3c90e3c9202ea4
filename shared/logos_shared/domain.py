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
    """A typed parameter of a schema or predicate, e.g. ``?b - Block``."""

    name: ParamName
    type: Name


class Predicate(msgspec.Struct, frozen=True):
    """A relation with typed arguments, e.g. ``holding(?g - Gripper, ?b - Block)``.

    Parameter names are informational only (they may repeat); arity and types matter.
    """

    name: Name
    parameters: tuple[Parameter, ...] = ()

    @property
    def arity(self) -> int:
        return len(self.parameters)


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
