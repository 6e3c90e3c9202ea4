"""Typed reads of record properties: every property of the layout is read here, and a value of the
wrong kind raises `InvalidRecord` naming the node and the property."""

from __future__ import annotations

import math
from collections.abc import Mapping

from logos_shared.errors import BadRequest
from logos_shared.graph import NodeRecord, PropertyValue


class InvalidRecord(BadRequest):
    """A graph record does not have the layout its kind needs; ``record`` (its name, else its uuid)
    and ``property`` say where."""

    def __init__(self, record: str, prop: str, problem: str) -> None:
        super().__init__(f"record {record!r}, property {prop!r}: {problem}", record=record, property=prop)
        self.record = record
        self.property = prop
        self.problem = problem


class Props:
    """The properties of one node, read with the type the layout gives them."""

    def __init__(self, node: NodeRecord) -> None:
        self.node = node
        self.raw: Mapping[str, PropertyValue] = node.properties
        name = self.raw.get("name")
        self.who = name if isinstance(name, str) and name else node.uuid

    def fail(self, prop: str, problem: str) -> InvalidRecord:
        return InvalidRecord(self.who, prop, problem)

    def has(self, prop: str) -> bool:
        return self.raw.get(prop) is not None

    def _given(self, prop: str, required: bool) -> PropertyValue | None:
        """The raw value; None when absent, which only an optional property may be."""
        value = self.raw.get(prop)
        if value is None and required:
            raise self.fail(prop, "missing")
        return value

    def text(self, prop: str, default: str | None = None) -> str:
        value = self._given(prop, default is None)
        if value is None:
            return default
        if not isinstance(value, str):
            raise self.fail(prop, f"must be text, not {value!r}")
        return value

    def optional_text(self, prop: str) -> str | None:
        return self.text(prop) if self.has(prop) else None

    def number(self, prop: str, default: float | None = None) -> float:
        value = self._given(prop, default is None)
        if value is None:
            return default
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(prop, f"must be a number, not {value!r}")
        if not math.isfinite(value):
            raise self.fail(prop, f"must be finite, not {value!r}")
        return float(value)

    def optional_number(self, prop: str) -> float | None:
        return self.number(prop) if self.has(prop) else None

    def integer(self, prop: str, default: int | None = None) -> int:
        value = self._given(prop, default is None)
        if value is None:
            return default
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(prop, f"must be an integer, not {value!r}")
        return value

    def texts(self, prop: str) -> tuple[str, ...]:
        """A list of text; absent is empty."""
        value = self.raw.get(prop)
        if value is None:
            return ()
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(prop, f"must be a list of text, not {value!r}")
        return tuple(value)


def put(props: dict[str, PropertyValue], **values: PropertyValue | None) -> dict[str, PropertyValue]:
    """``props`` with the values that are not None (an absent optional property is not written)."""
    props.update({k: v for k, v in values.items() if v is not None})
    return props
