"""The time and memory bounds of a search.

``Limits.reached`` is asked at every expansion: past the deadline it says ``"time"``; past the
memory limit (the process's resident memory, read on the first expansion and every
``MEMORY_CHECK_EVERY`` after) it says ``"memory"`` (``LimitReached("memory")`` for the caller).
"""

from __future__ import annotations

import os
import time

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


class Limits:
    """A search's deadline (``time.perf_counter()`` value) and memory limit (bytes); None: unbounded."""

    __slots__ = ("deadline", "memory_limit", "_next_memory_check")

    def __init__(self, deadline: float | None, memory_limit: int | None) -> None:
        self.deadline = deadline
        self.memory_limit = memory_limit
        self._next_memory_check = 0

    def reached(self, expanded: int) -> str | None:
        """``"time"``, ``"memory"`` or None, after ``expanded`` expansions."""
        if self.deadline is not None and time.perf_counter() > self.deadline:
            return "time"
        if self.memory_limit is not None and expanded >= self._next_memory_check:
            self._next_memory_check = expanded + MEMORY_CHECK_EVERY
            if over(self.memory_limit):
                return "memory"
        return None
