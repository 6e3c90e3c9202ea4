"""Message schemas of every LOGOS service, one module per service, and the JSON Schema export."""

from __future__ import annotations

import importlib
import typing
from typing import Any

import msgspec

from logos_shared.messages.base import SCHEMA_VERSION, Endpoint, Error, Topic

SERVICE_MODULES = ("hcg_store", "validator", "talos", "sophia", "hermes", "dashboard")


def endpoints() -> list[Endpoint]:
    """Every queryable of every service."""
    out: list[Endpoint] = []
    for name in SERVICE_MODULES:
        out.extend(importlib.import_module(f"logos_shared.messages.{name}").ENDPOINTS)
    return out


def topics() -> list[Topic]:
    out: list[Topic] = []
    for name in SERVICE_MODULES:
        out.extend(importlib.import_module(f"logos_shared.messages.{name}").TOPICS)
    return out


def _members(kind: Any) -> tuple[Any, ...]:
    return typing.get_args(kind) or (kind,)


def json_schema() -> dict[str, Any]:
    """One JSON Schema document describing every request, reply and event on the bus."""
    from logos_shared import keys

    types: list[Any] = [Error]
    for ep in endpoints():
        types += [ep.request, *_members(ep.reply)]
    for tp in topics():
        types.append(tp.event)
    unique = list(dict.fromkeys(types))
    schemas, components = msgspec.json.schema_components(unique, ref_template="#/$defs/{name}")
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "LOGOS bus messages",
        "x-schema-version": SCHEMA_VERSION,
        "x-endpoints": [
            {
                "key": keys.query_key(ep.service, ep.verb),
                "request": schemas[unique.index(ep.request)],
                "reply": {"oneOf": [schemas[unique.index(t)] for t in _members(ep.reply)] + [schemas[0]]},
            }
            for ep in endpoints()
        ],
        "x-topics": [
            {"key": keys.event_key(tp.name), "event": schemas[unique.index(tp.event)]} for tp in topics()
        ],
        "$defs": components,
    }
