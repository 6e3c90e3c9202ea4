"""What a crash leaves behind: plans and steps still marked running, marked interrupted with the reason."""

from __future__ import annotations

import msgspec

from logos_shared import records
from logos_shared.graph import GraphChange
from logos_shared.records import StoredPlan

RUNNING = "running"
INTERRUPTED = "interrupted"


def interrupted_change(stored: StoredPlan, reason: str) -> GraphChange:
    """The plan and its steps still marked running, marked interrupted; the reason is added to each
    one's description."""

    def described(before: str) -> str:
        return f"{before}; {INTERRUPTED}: {reason}" if before else f"{INTERRUPTED}: {reason}"

    header = msgspec.structs.replace(stored.header, status=INTERRUPTED,
                                     description=described(stored.header.description))
    steps = [msgspec.structs.replace(s, status=INTERRUPTED, description=described(s.description))
             for s in stored.steps if s.status == RUNNING]
    return records.status_change(header, steps)
