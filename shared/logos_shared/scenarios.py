"""Demo scenarios, registered per domain as data in its folder: ``ontology/domains/<name>/scenarios.toml``.

Each ``[[scenarios]]`` entry names a scenario of that domain (names are unique over every domain) and
gives, as typed values once read,

- ``request``: the sentence sent to hermes, and ``goal``: the same as a formal goal;
- ``setup``: formal goals achieved first, in order, through the physics (the start it needs);
- ``entities``: bodies added to the HCG for this scenario only (an obstacle), or entities of the
  domain's scene changed for it (a heavier block: the scene entity's uuid with other properties), as
  entity views;
- ``properties``: physical properties of the domain's scene entities that differ for this scenario
  (a heavy block, a fast gantry), by entity name, only those that differ (`Scenario.changed_nodes`);
- ``disturbance``: armed in talos before the goal (a push after a step, or talos stopping);
- ``expect``: the outcome: whether sophia achieves the goal, the facts talos's observation must show
  at the end, and ranges the positions of named joints must be in (a drawer's slide).

Scenarios are not imported with a domain: they run on their own domain's default scene.
"""

from __future__ import annotations

import functools
import tomllib
from collections.abc import Iterable
from pathlib import Path

import msgspec

from logos_shared.domain import Goal
from logos_shared.domains import DomainError, domain_names, resolve
from logos_shared.facts import Fact
from logos_shared.graph import NodeRecord
from logos_shared.messages.talos import Disturb
from logos_shared.records import EntityView

SCENARIOS_FILE = "scenarios.toml"


class JointRange(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Bounds a joint's position must be within (metres or radians); a missing bound does not bound."""

    min: float | None = None
    max: float | None = None

    def holds(self, value: float) -> bool:
        return (self.min is None or value >= self.min) and (self.max is None or value <= self.max)


class Expected(msgspec.Struct, frozen=True):
    """The outcome a scenario succeeds with."""

    achieved: bool = True
    """Sophia reports the goal achieved (False: it must report the goal failed)."""
    facts: tuple[Fact, ...] = ()
    """Facts talos's observation shows at the end."""
    joints: dict[str, JointRange] = {}
    """Joint name -> the range talos's observation shows its position in at the end."""


class Scenario(msgspec.Struct, frozen=True):
    """One demo scenario of a domain."""

    name: str
    domain: str
    summary: str
    request: str
    goal: Goal
    setup: tuple[Goal, ...] = ()
    entities: tuple[EntityView, ...] = ()
    properties: dict[str, dict[str, float]] = {}
    """Entity name -> property -> value: what the scenario changes in the default scene's entities."""
    disturbance: Disturb | None = None
    expect: Expected = Expected()

    def changed_nodes(self, nodes: Iterable[NodeRecord]) -> tuple[NodeRecord, ...]:
        """The default scene's nodes whose properties the scenario changes, changed (the others left out).

        Raises `DomainError` naming an entity the scene does not have."""
        out = [NodeRecord(n.uuid, n.labels, {**n.properties, **self.properties[n.properties["name"]]})
               for n in nodes if n.properties.get("name") in self.properties]
        missing = set(self.properties) - {n.properties["name"] for n in out}
        if missing:
            raise DomainError(f"scenario {self.name!r} changes entities its scene does not have: "
                              f"{', '.join(sorted(missing))}", item=self.name)
        return tuple(out)


class _ExpectedText(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    achieved: bool = True
    facts: tuple[str, ...] = ()
    joints: dict[str, JointRange] = {}


class _ScenarioText(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    name: str
    summary: str
    request: str
    goal: str
    setup: tuple[str, ...] = ()
    entities: tuple[EntityView, ...] = ()
    properties: dict[str, dict[str, float]] = {}
    disturbance: Disturb | None = None
    expect: _ExpectedText = _ExpectedText()


class _File(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    scenarios: tuple[_ScenarioText, ...] = ()


def _typed(raw: _ScenarioText, domain: str, file: Path) -> Scenario:
    try:
        return Scenario(
            name=raw.name, domain=domain, summary=raw.summary, request=raw.request, goal=Goal.parse(raw.goal),
            setup=tuple(Goal.parse(g) for g in raw.setup), entities=raw.entities, properties=raw.properties,
            disturbance=raw.disturbance,
            expect=Expected(achieved=raw.expect.achieved, facts=tuple(Fact.parse(f) for f in raw.expect.facts),
                            joints=raw.expect.joints),
        )
    except ValueError as exc:
        raise DomainError(f"scenario {raw.name!r}: {exc}", file=file, item=raw.name) from exc


def domain_scenarios(domain: str | Path) -> tuple[Scenario, ...]:
    """The scenarios of one domain folder (none without a ``scenarios.toml``)."""
    folder = resolve(domain)
    file = folder.path / SCENARIOS_FILE
    if not file.is_file():
        return ()
    try:
        raw = msgspec.convert(tomllib.loads(file.read_text()), _File)
    except (tomllib.TOMLDecodeError, msgspec.ValidationError) as exc:
        raise DomainError(f"malformed scenarios: {exc}", file=file) from exc
    return tuple(_typed(s, folder.name, file) for s in raw.scenarios)


@functools.lru_cache(maxsize=1)
def all_scenarios() -> dict[str, Scenario]:
    """Every domain's scenarios by name; a name two scenarios share is a `DomainError` naming both."""
    out: dict[str, Scenario] = {}
    for domain in domain_names():
        for scenario in domain_scenarios(domain):
            if scenario.name in out:
                raise DomainError(f"scenario {scenario.name!r} is also a scenario of {out[scenario.name].domain}",
                                  file=resolve(domain).path / SCENARIOS_FILE, item=scenario.name)
            out[scenario.name] = scenario
    return out
