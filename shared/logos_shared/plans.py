"""Plans as they cross the bus: ground steps, causal links, necessary orderings, and explanations.

A ``Plan`` is a sequence of ground ``PlanStep`` s with its **causal links** (``producer --fact-->
consumer``; ``INIT`` (-1) stands for the initial state, ``GOAL`` (-2) for the goal) and its
**necessary orderings** (from causal links and threats; ``precedes`` is their transitive reduction,
the PRECEDES edges of the HCG). Sophia computes them; hermes renders them; apollo shows them.

A step of an ADL domain says in ``because`` under which condition it changed a fact: the condition
of the conditional effect that fired, or the body of the axiom that derived the fact. A causal link
from such a step carries that condition (``condition``, ``condition_not``).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Literal

import msgspec

from logos_shared.facts import Fact
from logos_shared.world import AnyFailure

INIT = -1
GOAL = -2


def step_label(i: int) -> str:
    return "INIT" if i == INIT else "GOAL" if i == GOAL else f"step {i}"


class Because(msgspec.Struct, frozen=True):
    """Why a step made ``fact`` true (false when ``negated``): the facts that held (``requires``) and
    did not (``requires_not``) for it to happen: the condition of the conditional effect that fired,
    in the state before the step, or (``derived``) the body of the axiom that derived the fact, in
    the state after it."""

    fact: Fact
    negated: bool = False
    requires: tuple[Fact, ...] = ()
    requires_not: tuple[Fact, ...] = ()
    derived: bool = False

    def __str__(self) -> str:
        parts = [str(f) for f in self.requires] + [f"not {f}" for f in self.requires_not]
        return ", ".join(parts) if parts else "always"


class PlanStep(msgspec.Struct, frozen=True):
    """One ground action of a plan, with its ground preconditions and effects."""

    index: int
    schema: str
    args: tuple[str, ...]
    cost: float = 1.0
    requires: tuple[Fact, ...] = ()
    requires_not: tuple[Fact, ...] = ()
    causes: tuple[Fact, ...] = ()
    deletes: tuple[Fact, ...] = ()
    because: tuple[Because, ...] = ()
    """The conditions of the changes that came from conditional effects or axioms."""

    @property
    def signature(self) -> str:
        """``Schema(arg, ...)``, the form used to exclude a ground action."""
        return f"{self.schema}({', '.join(self.args)})"

    def __str__(self) -> str:
        return self.signature


class CausalLink(msgspec.Struct, frozen=True):
    """``producer`` makes ``fact`` true (false when ``negated``) for ``consumer`` to use."""

    producer: int
    fact: Fact
    consumer: int
    negated: bool = False
    condition: tuple[Fact, ...] = ()
    """With ``condition_not``: the producer's ``because`` for the fact (empty for a plain effect)."""
    condition_not: tuple[Fact, ...] = ()

    @property
    def literal(self) -> str:
        return f"not {self.fact}" if self.negated else str(self.fact)

    @property
    def produced(self) -> str:
        """The literal with the condition under which the producer made it hold."""
        if not self.condition and not self.condition_not:
            return self.literal
        when = ", ".join([str(f) for f in self.condition] + [f"not {f}" for f in self.condition_not])
        return f"{self.literal} (as {when})"

    def __str__(self) -> str:
        return f"{step_label(self.producer)} --{self.produced}--> {step_label(self.consumer)}"


class OrderingReason(msgspec.Struct, frozen=True):
    """Why one step must precede another.

    ``kind='causal_link'``: the pair is the link's producer and consumer.
    ``kind='threat'``: step ``threat`` falsifies the fact of ``link``, so it must come before the
    link's producer or after its consumer.
    """

    kind: Literal["causal_link", "threat"]
    link: CausalLink
    threat: int | None = None

    def __str__(self) -> str:
        if self.kind == "causal_link":
            return f"causal link on {self.link.literal} ({self.link})"
        verb = "makes true" if self.link.negated else "deletes"
        fact = self.link.fact
        return f"threat: {step_label(self.threat)} {verb} {fact} needed by link {self.link}"


class Ordering(msgspec.Struct, frozen=True):
    """Step ``before`` must precede step ``after``, for the given reasons."""

    before: int
    after: int
    reasons: tuple[OrderingReason, ...] = ()

    def __str__(self) -> str:
        why = "; ".join(str(r) for r in self.reasons)
        return f"{step_label(self.before)} < {step_label(self.after)} ({why})"


class Plan(msgspec.Struct, frozen=True):
    """A sequential plan with its causal links and necessary orderings."""

    steps: tuple[PlanStep, ...]
    causal_links: tuple[CausalLink, ...] = ()
    orderings: tuple[Ordering, ...] = ()
    """Every directly forced ordering (one per pair, all reasons)."""
    precedes: tuple[Ordering, ...] = ()
    """The transitive reduction of ``orderings`` (the PRECEDES edges)."""
    cost: float = 0.0

    def __len__(self) -> int:
        return len(self.steps)

    @property
    def signatures(self) -> list[str]:
        return [s.signature for s in self.steps]

    def ordering_closure(self) -> frozenset[tuple[int, int]]:
        """All pairs ``(a, b)`` such that step ``a`` must precede step ``b``."""
        reach = reachability(len(self.steps), [(o.before, o.after) for o in self.orderings])
        out = set()
        for a, bits in enumerate(reach):
            b = 0
            while bits:
                if bits & 1:
                    out.add((a, b))
                bits >>= 1
                b += 1
        return frozenset(out)

    def __str__(self) -> str:
        return "\n".join(f"{i}: {s.signature}" for i, s in enumerate(self.steps))


def reachability(n: int, edges: Iterable[tuple[int, int]]) -> list[int]:
    """Bitset of steps reachable from each step (edges go forward in sequence order)."""
    succ: list[list[int]] = [[] for _ in range(n)]
    for a, b in edges:
        succ[a].append(b)
    reach = [0] * n
    for a in range(n - 1, -1, -1):
        bits = 0
        for b in succ[a]:
            bits |= (1 << b) | reach[b]
        reach[a] = bits
    return reach


class StepJustification(msgspec.Struct, frozen=True, tag="step_justification"):
    """Step ``step`` is needed: ``chain`` leads from it through causal links to the goal.

    ``labels[k]`` names the producer of ``chain[k]`` (and ``labels[-1]`` the goal).
    """

    step: int
    chain: tuple[CausalLink, ...]
    labels: tuple[str, ...]

    def __str__(self) -> str:
        parts = []
        for k, link in enumerate(self.chain):
            lead = self.labels[k] if k == 0 else "which"
            parts.append(f"{lead} produces {link.produced} used by {self.labels[k + 1]}")
        return ", ".join(parts)


class StepNotNeeded(msgspec.Struct, frozen=True, tag="step_not_needed"):
    """No chain of causal links leads from the step to the goal."""

    step: int
    label: str

    def __str__(self) -> str:
        return f"{self.label} contributes nothing the goal depends on"


class OrderingExplanation(msgspec.Struct, frozen=True, tag="ordering_explanation"):
    """``before`` must precede ``after``: ``chain`` is a path of forced orderings between them
    (one element when the ordering is direct); each carries its reasons."""

    before: int
    after: int
    chain: tuple[Ordering, ...]
    labels: tuple[str, ...]

    @property
    def direct(self) -> bool:
        return len(self.chain) == 1

    def __str__(self) -> str:
        parts = []
        for k, o in enumerate(self.chain):
            why = "; ".join(str(r) for r in o.reasons)
            parts.append(f"{self.labels[k]} must precede {self.labels[k + 1]} because {why}")
        return "\n".join(parts)


class NotOrdered(msgspec.Struct, frozen=True, tag="not_ordered"):
    """Nothing forces ``before`` to precede ``after``."""

    before: int
    after: int
    labels: tuple[str, str]

    def __str__(self) -> str:
        return f"{self.labels[0]} need not precede {self.labels[1]}"


class Citation(msgspec.Struct, frozen=True):
    """An HCG node an answer rests on: its uuid and what it is (``step 2 Grasp(…) of plan 1a2b…``,
    ``state in(red_block, target_bin)``, ``schema Grasp``, ``entity red_block``)."""

    uuid: str
    node: str


class AlternativeComparison(msgspec.Struct, frozen=True, tag="alternative_comparison"):
    """Why step ``step`` (``chosen``) rather than ``alternative``: the goal planned again with the
    alternative forced in, compared by feasibility and cost.

    ``verdict``: ``infeasible`` (no plan uses the alternative: ``reason`` says why, ``missing`` lists
    its preconditions that cannot be reached), ``costlier``, ``as_good`` or ``cheaper`` (than
    ``cost``). ``lost_links``: the causal links the chosen step provides that the alternative does not;
    ``not_ready``: the alternative's preconditions that do not hold where the chosen step stands."""

    step: int
    chosen: str
    alternative: str
    verdict: Literal["infeasible", "costlier", "as_good", "cheaper"]
    cost: float
    alternative_cost: float | None = None
    alternative_steps: tuple[str, ...] = ()
    lost_links: tuple[CausalLink, ...] = ()
    not_ready: tuple[Fact, ...] = ()
    missing: tuple[Fact, ...] = ()
    reason: str = ""
    failure: str = ""
    """A failure of the alternative recorded in the HCG for the same goal (a rehearsal in the physics)."""
    cites: tuple[Citation, ...] = ()

    def __str__(self) -> str:
        if self.verdict == "infeasible":
            return f"{self.alternative} cannot replace {self.chosen}: {self.reason}"
        lost = "; ".join(f"{self.chosen} makes {l.literal} true for {step_label(l.consumer)}" for l in self.lost_links)
        return (f"with {self.alternative} instead of {self.chosen} the plan costs {self.alternative_cost:g} "
                f"rather than {self.cost:g} ({self.verdict})" + (f"; {lost}" if lost else ""))


class NoPlanExplanation(msgspec.Struct, frozen=True, tag="no_plan_explanation"):
    """Why no plan reaches the goal: ``core``, a minimal set of its facts that no plan reaches together
    (each one needed for that); ``uncaused``: goal facts no action of the domain makes true (and that do
    not hold now); ``relaxation``: the fewest goal facts to give up for a plan to exist, with that plan
    (``relaxed_steps``, ``relaxed_cost``); empty when giving up facts does not help."""

    goal_facts: tuple[Fact, ...]
    core: tuple[Fact, ...]
    reason: str
    uncaused: tuple[Fact, ...] = ()
    relaxation: tuple[Fact, ...] = ()
    relaxed_steps: tuple[str, ...] = ()
    relaxed_cost: float | None = None
    cites: tuple[Citation, ...] = ()

    def __str__(self) -> str:
        text = f"no plan reaches {', '.join(map(str, self.core))} together: {self.reason}"
        if self.relaxation:
            text += (f"; without {', '.join(map(str, self.relaxation))} a plan of {len(self.relaxed_steps)} steps "
                     f"(cost {self.relaxed_cost:g}) exists")
        return text


class PlanExists(msgspec.Struct, frozen=True, tag="plan_exists"):
    """The goal asked about does have a plan now: its steps and cost."""

    goal_facts: tuple[Fact, ...]
    steps: tuple[str, ...]
    cost: float
    cites: tuple[Citation, ...] = ()

    def __str__(self) -> str:
        return f"there is a plan: {'; '.join(self.steps) or 'nothing to do'} (cost {self.cost:g})"


class Replacement(msgspec.Struct, frozen=True):
    """Why plan ``plan_id`` was replaced by ``replaced_by``.

    ``kind='rehearsal'``: step ``step`` failed in the rehearsal (``failure``, as the physics measured it)
    and was excluded; ``kind='observation'``: after the steps done, the world showed ``contradicted``
    facts false that the plan had caused (and ``unexpected`` facts true); ``links`` are the plan's
    causal links whose facts the observation contradicted, from the step that made them to the step
    that still needed them."""

    plan_id: str
    replaced_by: str
    kind: Literal["rehearsal", "observation"]
    step: int | None = None
    signature: str = ""
    failure: AnyFailure | None = None
    contradicted: tuple[Fact, ...] = ()
    unexpected: tuple[Fact, ...] = ()
    links: tuple[CausalLink, ...] = ()
    steps: tuple[str, ...] = ()
    """The signatures of the replaced plan's steps (to name the producers and consumers of ``links``)."""


class ReplanExplanation(msgspec.Struct, frozen=True, tag="replan_explanation"):
    """Why the plans of one goal replaced each other, in order (none: the first plan was kept)."""

    goal_id: str
    plans: tuple[str, ...]
    replacements: tuple[Replacement, ...]
    cites: tuple[Citation, ...] = ()

    def __str__(self) -> str:
        if not self.replacements:
            return f"goal {self.goal_id} was not replanned: its first plan was kept"
        out = []
        for r in self.replacements:
            if r.kind == "rehearsal":
                out.append(f"plan {r.plan_id[:8]} was replaced by {r.replaced_by[:8]}: the rehearsal of {r.signature} "
                           f"failed ({r.failure.explain() if r.failure else 'no account'})")
            else:
                out.append(f"plan {r.plan_id[:8]} was replaced by {r.replaced_by[:8]}: the observation contradicted "
                           + (", ".join(str(l) for l in r.links) or ", ".join(map(str, r.contradicted))))
        return "\n".join(out)


class WhatIf(msgspec.Struct, frozen=True, tag="what_if"):
    """The plan for a goal if the current state were changed (``added`` true, ``removed`` false),
    beside the plan from the current state; nothing executed, nothing written."""

    added: tuple[Fact, ...]
    removed: tuple[Fact, ...]
    goal_facts: tuple[Fact, ...]
    feasible: bool
    steps: tuple[str, ...] = ()
    cost: float | None = None
    reason: str = ""
    current_feasible: bool = False
    current_steps: tuple[str, ...] = ()
    current_cost: float | None = None
    cites: tuple[Citation, ...] = ()

    def __str__(self) -> str:
        change = ", ".join([str(f) for f in self.added] + [f"not {f}" for f in self.removed])
        then = (f"a plan of {len(self.steps)} steps, cost {self.cost:g}" if self.feasible
                else f"no plan ({self.reason})")
        now = (f"{len(self.current_steps)} steps, cost {self.current_cost:g}" if self.current_feasible
               else "no plan")
        return f"if {change}: {then}; now: {now}"


Explanation = (StepJustification | StepNotNeeded | OrderingExplanation | NotOrdered | AlternativeComparison
               | NoPlanExplanation | PlanExists | ReplanExplanation | WhatIf)
"""An answer to "why this step?", "why this order?", "why not that step?", "why is there no plan?",
"why did you replan?" or "what if …?"."""
