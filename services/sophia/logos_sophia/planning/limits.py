"""The memory bound of a planner call: the process's resident memory, read cheaply.

Searches check it on their first expansion and every ``MEMORY_CHECK_EVERY`` after and stop with status ``"memory"``
(``LimitReached("memory")``) once it passes the caller's limit.
"""

from __future__ import annotations

import os

MEMORY_CHECK_EVERY = 256

_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def resident_bytes() -> int:
    """The resident memory of this process now (its peak where /proc is not available)."""
    try:
        with open("/proc/self/statm", "rb") as fh:
            return int(fh.read().split()[1]) * _PAGE
    except OSError:
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def over(limit: int | None) -> bool:
    """Whether resident memory exceeds ``limit`` bytes (never, for ``None``)."""
    return limit is not None and resident_bytes() > limit
