"""Key expressions of the LOGOS bus, built here and nowhere else.

``logos/<service>/<verb>/<instance>`` for queryables (one key per serving instance, so a caller
addresses the instance it picked from the live tokens), ``logos/events/<topic>`` for pub/sub, and
``logos/alive/<service>/<instance>`` for liveliness tokens.
"""

from __future__ import annotations

import re

PREFIX = "logos"
_CHUNK = re.compile(r"^[A-Za-z0-9_\-.]+$")


def _chunk(value: str, what: str) -> str:
    if not _CHUNK.match(value):
        raise ValueError(f"invalid {what} for a key expression: {value!r}")
    return value


def query_key(service: str, verb: str) -> str:
    """The service key of a verb: its instances serve the keys below it."""
    return f"{PREFIX}/{_chunk(service, 'service')}/{_chunk(verb, 'verb')}"


def instance_key(service: str, verb: str, instance: str) -> str:
    """The key one instance of a service answers a verb on."""
    return f"{query_key(service, verb)}/{_chunk(instance, 'instance')}"


def instances_pattern(service: str, verb: str) -> str:
    """Matches the keys of a verb at every instance of its service."""
    return f"{query_key(service, verb)}/*"


def service_pattern(service: str) -> str:
    """Matches every queryable of one service, at every instance."""
    return f"{PREFIX}/{_chunk(service, 'service')}/*/*"


def event_key(topic: str) -> str:
    return f"{PREFIX}/events/{'/'.join(_chunk(p, 'topic') for p in topic.split('/'))}"


def alive_key(service: str, instance: str) -> str:
    return f"{PREFIX}/alive/{_chunk(service, 'service')}/{_chunk(instance, 'instance')}"


def alive_pattern(service: str | None = None) -> str:
    """Matches the liveliness tokens of one service, or of all services."""
    return f"{PREFIX}/alive/{_chunk(service, 'service') if service else '*'}/*"


def parse_alive_key(key: str) -> tuple[str, str]:
    """(service, instance) of a liveliness token key."""
    parts = key.split("/")
    if len(parts) != 4 or parts[0] != PREFIX or parts[1] != "alive":
        raise ValueError(f"not a liveliness key: {key!r}")
    return parts[2], parts[3]
