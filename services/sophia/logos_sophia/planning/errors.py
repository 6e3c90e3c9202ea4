"""Typed errors for misuse of the planner (a malformed model or goal, unreadable PDDL).

A problem that is merely unsolvable is not an error: the planner returns an ``Unsolvable`` value.
"""

from __future__ import annotations


class PlanningModelError(ValueError):
    """The domain model or goal is malformed: unknown type, entity or predicate, bad arity, ..."""


class PddlError(ValueError):
    """Base class of the errors raised while reading PDDL."""


def _where(line: int | None, column: int | None) -> str:
    if line is None:
        return ""
    return f"line {line}, column {column}" if column is not None else f"line {line}"


class PddlSyntaxError(PddlError):
    """The PDDL text is not well formed; ``line`` and ``column`` (1-based) place the offending token."""

    def __init__(self, message: str, line: int | None = None, column: int | None = None) -> None:
        self.line = line
        self.column = column
        where = _where(line, column)
        super().__init__(f"{where}: {message}" if where else message)


class PddlUnsupported(PddlError):
    """The PDDL uses a requirement or construct this planner does not handle.

    ``construct`` names it (e.g. ``:conditional-effects`` or ``when``).
    """

    def __init__(self, construct: str, why: str, line: int | None = None, column: int | None = None) -> None:
        self.construct = construct
        self.line = line
        self.column = column
        where = _where(line, column)
        super().__init__(f"unsupported PDDL {construct}{f' ({where})' if where else ''}: {why}")
