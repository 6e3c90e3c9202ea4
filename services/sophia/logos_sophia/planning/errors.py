"""Typed errors for misuse of the planner (a malformed model or goal, unreadable PDDL).

A problem that is merely unsolvable is not an error: the planner returns an ``Unsolvable`` value.
"""

from __future__ import annotations


class PlanningModelError(ValueError):
    """The domain model or goal is malformed: unknown type, entity or predicate, bad arity, ..."""


class PddlError(ValueError):
    """Base class of the errors raised while reading PDDL."""


class PddlSyntaxError(PddlError):
    """The PDDL text is not well formed; ``line`` is the 1-based line of the offending token."""

    def __init__(self, message: str, line: int | None = None) -> None:
        self.line = line
        super().__init__(f"line {line}: {message}" if line is not None else message)


class PddlUnsupported(PddlError):
    """The PDDL uses a requirement or construct this planner does not handle.

    ``construct`` names it (e.g. ``:conditional-effects`` or ``when``).
    """

    def __init__(self, construct: str, why: str, line: int | None = None) -> None:
        self.construct = construct
        self.line = line
        where = f" (line {line})" if line is not None else ""
        super().__init__(f"unsupported PDDL {construct}{where}: {why}")
