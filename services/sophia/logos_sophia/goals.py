"""One world, one goal at a time: goals wait in order, each told how many goals are ahead of it."""

from __future__ import annotations

import logging
import threading
from collections import OrderedDict, deque
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

log = logging.getLogger("logos.sophia")

T = TypeVar("T")
K = TypeVar("K", bound=Hashable)


class Recent(Generic[K, T]):
    """The `size` most recently stored or read values by key, for values the HCG also holds (what
    falls out is read back from there), so a long-running sophia's memory does not grow with every goal."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: OrderedDict[K, T] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: K) -> T | None:
        with self._lock:
            value = self._items.get(key)
            if value is not None:
                self._items.move_to_end(key)
            return value

    def __setitem__(self, key: K, value: T) -> None:
        with self._lock:
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                self._items.popitem(last=False)

    def __len__(self) -> int:
        return len(self._items)


class GoalQueue(Generic[T]):
    """Runs `run(item)` for one item at a time, in the order they were submitted, on one thread.

    `before_each()` runs once at the start and before each item (sophia reconciles there what a
    crash left running: nothing of its own runs then), and `on_position(item, ahead)` tells each waiting item how many are ahead
    of it whenever that changes.
    """

    def __init__(self, run: Callable[[T], None], on_position: Callable[[T, int], None],
                 before_each: Callable[[], None] = lambda: None) -> None:
        self._run = run
        self._on_position = on_position
        self._before_each = before_each
        self._waiting: deque[T] = deque()
        self._busy = False
        self._closed = False
        self._cond = threading.Condition()
        self._thread = threading.Thread(target=self._work, name="goal-queue", daemon=True)
        self._thread.start()

    def submit(self, item: T) -> int:
        """Queue `item`; returns how many goals are ahead of it (0: it starts now)."""
        with self._cond:
            ahead = len(self._waiting) + (1 if self._busy else 0)
            self._waiting.append(item)
            self._cond.notify()
        if ahead:
            self._tell(item, ahead)
        return ahead

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify()

    def _tell(self, item: T, ahead: int) -> None:
        try:
            self._on_position(item, ahead)
        except Exception:
            log.exception("could not report a queue position")

    def _prepare(self) -> None:
        try:
            self._before_each()
        except Exception:
            log.exception("preparing the world for the next goal failed")

    def _work(self) -> None:
        self._prepare()
        while True:
            with self._cond:
                while not self._waiting and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                self._busy = True
                item = self._waiting.popleft()
                waiting = list(self._waiting)
            for ahead, other in enumerate(waiting, start=1):
                self._tell(other, ahead)
            self._prepare()
            try:
                self._run(item)
            except Exception:
                log.exception("a goal crashed")
            finally:
                with self._cond:
                    self._busy = False
