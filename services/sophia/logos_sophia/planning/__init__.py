"""Sophia's planning library: ground a typed lifted domain model, search for a plan, and explain it.

Pure Python; no messaging or database imports. Typical use::

    from logos_sophia.planning import solve, PlanFound

    result = solve(model, goal, time_limit=5.0)
    if isinstance(result, PlanFound):
        for step in result.plan.steps: ...
        result.plan.precedes       # PRECEDES edges (transitive reduction), each with reasons

``pddl`` reads PDDL domains and problems into the same model and writes IPC plans.
"""

# Names are imported on first use (PEP 562) so the command line starts quickly.
_EXPORTS = {
    "logos_sophia.planning.errors": ("PddlError", "PddlSyntaxError", "PddlUnsupported", "PlanningModelError"),
    "logos_sophia.planning.explain": (
        "NotOrdered",
        "OrderingExplanation",
        "StepJustification",
        "StepNotNeeded",
        "explain_order",
        "explain_step",
    ),
    "logos_sophia.planning.plan": (
        "GOAL",
        "INIT",
        "CausalLink",
        "LimitReached",
        "Ordering",
        "OrderingReason",
        "Plan",
        "PlanFound",
        "PlanResult",
        "PlanStep",
        "SearchStats",
        "Unsolvable",
        "ValidationReport",
        "build_plan",
        "validate",
    ),
    "logos_sophia.planning.planner": ("solve", "solve_pddl"),
}
_WHERE = {name: mod for mod, names in _EXPORTS.items() for name in names}


def __getattr__(name: str):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))


__all__ = [
    "GOAL",
    "INIT",
    "CausalLink",
    "LimitReached",
    "NotOrdered",
    "Ordering",
    "OrderingExplanation",
    "OrderingReason",
    "PddlError",
    "PddlSyntaxError",
    "PddlUnsupported",
    "Plan",
    "PlanFound",
    "PlanResult",
    "PlanStep",
    "PlanningModelError",
    "SearchStats",
    "StepJustification",
    "StepNotNeeded",
    "Unsolvable",
    "ValidationReport",
    "build_plan",
    "explain_order",
    "explain_step",
    "solve",
    "solve_pddl",
    "validate",
]
