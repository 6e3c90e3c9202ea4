"""Light stand-ins for the domain-model value types, for the command line only.

``python -m logos_sophia.planning`` reads PDDL, grounds and searches, and prints the plan; it never
sends a model over the bus, so it need not pay for importing the validated value types of
``logos_shared`` (and their serialisation library), which costs a large share of a small
problem's run time. These classes carry the same attributes that grounding and search read
(``Fact.predicate``/``args``, ``Schema.requires`` and so on) and nothing else. Library callers
always get the real types from ``logos_shared``.
"""

from __future__ import annotations


class LiteFact(tuple):
    """``(predicate, args)`` as a tuple: hashable, ordered like ``Fact``."""

    __slots__ = ()

    def __new__(cls, predicate: str, args: tuple[str, ...] = ()):
        return tuple.__new__(cls, (predicate, args))

    @property
    def predicate(self) -> str:
        return self[0]

    @property
    def args(self) -> tuple[str, ...]:
        return self[1]

    @property
    def is_ground(self) -> bool:
        return not any(a.startswith("?") for a in self[1])

    def substitute(self, binding: dict[str, str]) -> LiteFact:
        return LiteFact(self[0], tuple(binding.get(a, a) for a in self[1]))

    def __str__(self) -> str:
        return f"{self[0]}({', '.join(self[1])})"

    def __repr__(self) -> str:
        return f"LiteFact({self[0]!r}, {self[1]!r})"


class _Record:
    __slots__ = ()
    _defaults: dict = {}

    def __init__(self, *args, **kwargs) -> None:
        names = self.__slots__
        for name, value in zip(names, args):
            object.__setattr__(self, name, value)
        for name in names[len(args):]:
            object.__setattr__(self, name, kwargs.pop(name) if name in kwargs else self._defaults[name])
        if kwargs:
            raise TypeError(f"unexpected fields {sorted(kwargs)}")

    def __repr__(self) -> str:
        inner = ", ".join(f"{n}={getattr(self, n)!r}" for n in self.__slots__)
        return f"{type(self).__name__}({inner})"


class TypeDef(_Record):
    __slots__ = ("name", "parent")
    _defaults = {"parent": None}


class Parameter(_Record):
    __slots__ = ("name", "type")


class Predicate(_Record):
    __slots__ = ("name", "parameters")
    _defaults = {"parameters": ()}

    @property
    def arity(self) -> int:
        return len(self.parameters)


class Schema(_Record):
    """An action schema; beyond ``Schema``'s fields it may carry what only PDDL read for the command
    line has: ``out_arity`` (how many leading parameters the plan prints; the rest are
    existential), ``variant`` (one disjunct of a disjunctive precondition), ``cost_terms``
    (numbers and cost-function terms summed per grounding) and ``conditional`` (``EffectRule`` s)."""

    __slots__ = ("name", "parameters", "requires", "requires_not", "causes", "deletes", "distinct", "equal",
                 "cost", "description", "out_arity", "variant", "cost_terms", "conditional")
    _defaults = {"parameters": (), "requires": (), "requires_not": (), "causes": (), "deletes": (), "distinct": (),
                 "equal": (), "cost": 1.0, "description": "", "out_arity": None, "variant": 0, "cost_terms": (),
                 "conditional": ()}


class EffectRule(_Record):
    """A conditional (or quantified) effect of an action schema: its parameters are the schema's
    (the first ``owner_arity``) and the effect's own; ``requires``/``requires_not`` hold the
    schema's preconditions and the effect's condition (``cond_requires``/``cond_requires_not``)."""

    __slots__ = ("name", "parameters", "requires", "requires_not", "causes", "deletes", "distinct", "equal",
                 "cond_requires", "cond_requires_not", "owner_arity")
    _defaults = {"requires_not": (), "causes": (), "deletes": (), "distinct": (), "equal": (),
                 "cond_requires": (), "cond_requires_not": ()}


class AxiomRule(_Record):
    """A rule of a derived predicate: ``causes`` is its one head fact, derived where the body holds."""

    __slots__ = ("name", "parameters", "requires", "requires_not", "causes", "deletes", "distinct", "equal")
    _defaults = {"requires_not": (), "deletes": (), "distinct": (), "equal": ()}


class Entity(_Record):
    __slots__ = ("name", "type")


class DomainModel(_Record):
    """``DomainModel``'s fields plus ``axioms`` (``AxiomRule`` s), ``derived`` (their predicates),
    ``hidden`` (the derived predicates the compilation made for quantified or disjunctive formulas),
    ``values`` (cost functions of the problem's init) and ``general_cost`` (the domain has costs)."""

    __slots__ = ("name", "types", "predicates", "schemas", "entities", "facts", "axioms", "derived", "hidden",
                 "values", "general_cost")
    _defaults = {"types": (), "predicates": (), "schemas": (), "entities": (), "facts": (), "axioms": (),
                 "derived": frozenset(), "hidden": frozenset(), "values": {}, "general_cost": False}


class Goal(_Record):
    __slots__ = ("facts", "facts_not")
    _defaults = {"facts": (), "facts_not": ()}
