"""Waiting on a condition with a deadline: the one way tests synchronise with other processes."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

POLL_S = 0.05


def wait_until(predicate: Callable[[], T], deadline: float, what: str,
               abort: Callable[[], str | None] = lambda: None) -> T:
    """Poll `predicate` until it returns a truthy value, and return that value.

    Fails the test naming `what` if `deadline` seconds pass first, or as soon as `abort` returns a
    message (e.g. the process being waited on has exited). The deadline bounds a wait on a slow
    machine; it is not a measure of speed.
    """
    end = time.monotonic() + deadline
    while True:
        value = predicate()
        if value:
            return value
        problem = abort()
        if problem:
            raise AssertionError(f"while waiting for {what}: {problem}")
        if time.monotonic() >= end:
            raise AssertionError(f"{what}: not so after {deadline:g} s")
        time.sleep(POLL_S)


def wait_subscribed(bus_config, topic, deadline: float = 30.0) -> None:
    """Wait until the router knows a subscriber of `topic`, so that another process's events reach it.

    A publisher in a second session matches only once the subscription has propagated through the
    router, which is what a publisher in a service process needs too. The probe comes as the role that
    publishes `topic` (the router tells only a publisher of a topic about its subscribers).
    """
    from logos_shared import access, keys
    from logos_shared.bus import Bus

    # the probe publishes, so it comes as the role allowed to publish the topic
    role = next(r.name for r in access.load_roles(bus_config.roles_file) if topic.name in r.publishes)
    with Bus(bus_config, role=role) as probe:
        publisher = probe.session.declare_publisher(keys.event_key(topic.name))
        try:
            wait_until(lambda: publisher.matching_status.matching, deadline, f"a subscriber of {topic.name}")
        finally:
            publisher.undeclare()
