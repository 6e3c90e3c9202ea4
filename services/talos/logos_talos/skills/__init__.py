"""Physical skills, one module per domain, registered by schema name beside their code.

A domain's module (``logos_talos.skills.<domain>``) makes one `SkillSet` and registers on it

- a **skill** per process schema of the domain, with ``@SKILLS.skill(schema, params=..., budget=...,
  senses=...)``: the parameter types in the schema's order, the simulated-time budget in seconds, and
  the predicates whose facts show the skill's effect (what the monitor compares after the step);
- a **sensor** per predicate, with ``@SKILLS.sensor(predicate)``: a function of a `Percept` that
  derives the ground facts of that predicate from the physics;
- a **body kind** per Concept whose entities are bodies the gantry world does not build itself, with
  ``@SKILLS.body(concept)`` on a `logos_talos.bodies.BodyKind` subclass.

A skill set may import other domains' sets (their skills, sensors, body kinds and parameter kinds come along, and
its own registrations take precedence). `skills_for(domain)` imports the domain's module and returns
its set; `check_domain` compares a domain model with it, so every schema has a skill, every skill a
schema, every predicate a sensor.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from logos_shared.domain import DomainModel
from logos_shared.facts import Fact

if TYPE_CHECKING:
    from logos_shared.world import Step
    from logos_talos.bodies import BodyKind
    from logos_talos.controllers import Runner
    from logos_talos.sensing import Percept

SkillFn = Callable[["Runner", "Step"], None]
SensorFn = Callable[["Percept"], Iterable[Fact]]


@dataclass(frozen=True)
class Skill:
    """The controller of one process schema."""

    schema: str
    params: tuple[str, ...]
    """Parameter types, in the schema's parameter order."""
    budget: float
    """Simulated seconds the step may take (generous: a step that needs more has gone wrong)."""
    senses: tuple[str, ...]
    """Predicates whose facts show the skill's effect."""
    run: SkillFn
    module: str


@dataclass(frozen=True)
class Sensor:
    """Derives the facts of one predicate from the physics."""

    predicate: str
    derive: SensorFn
    module: str


class SkillSet:
    """The skills and sensors of one domain, with those of the domains it imports."""

    def __init__(self, domain: str, *, imports: Iterable[SkillSet] = (),
                 kinds: dict[str, tuple[str, ...]] | None = None) -> None:
        self.domain = domain
        self.imports = tuple(imports)
        self._skills: dict[str, Skill] = {}
        self._sensors: dict[str, Sensor] = {}
        self._bodies: dict[str, BodyKind] = {}
        self._kinds = dict(kinds or {})
        REGISTRY[domain] = self

    def skill(self, schema: str, *, params: tuple[str, ...], budget: float,
              senses: tuple[str, ...] = ()) -> Callable[[SkillFn], SkillFn]:
        """Register the decorated function as the skill of ``schema``."""

        def register(fn: SkillFn) -> SkillFn:
            if schema in self._skills:
                raise ValueError(f"{fn.__module__}: schema {schema!r} has two skills")
            self._skills[schema] = Skill(schema, tuple(params), float(budget), tuple(senses), fn, fn.__module__)
            return fn

        return register

    def sensor(self, predicate: str) -> Callable[[SensorFn], SensorFn]:
        """Register the decorated function as the sensor of ``predicate``."""

        def register(fn: SensorFn) -> SensorFn:
            if predicate in self._sensors:
                raise ValueError(f"{fn.__module__}: predicate {predicate!r} has two sensors")
            self._sensors[predicate] = Sensor(predicate, fn, fn.__module__)
            return fn

        return register

    def body(self, concept: str) -> Callable[[type[BodyKind]], type[BodyKind]]:
        """Register the decorated `BodyKind` subclass as the kind of body of ``concept``'s entities."""

        def register(cls: type[BodyKind]) -> type[BodyKind]:
            if concept in self._bodies:
                raise ValueError(f"{cls.__module__}: concept {concept!r} has two body kinds")
            cls.concept = concept
            self._bodies[concept] = cls()
            return cls

        return register

    def _merged(self, attr: str) -> dict:
        """One of the registries with those of the imported sets under it (own entries win)."""
        out: dict = {}
        for imp in self.imports:
            out.update(getattr(imp, attr.lstrip("_")))
        out.update(getattr(self, attr))
        return out

    @property
    def skills(self) -> dict[str, Skill]:
        return self._merged("_skills")

    @property
    def sensors(self) -> dict[str, Sensor]:
        return self._merged("_sensors")

    @property
    def bodies(self) -> dict[str, BodyKind]:
        """Concept -> the kind of body its entities are."""
        return self._merged("_bodies")

    @property
    def kinds(self) -> dict[str, tuple[str, ...]]:
        """Parameter type -> the entity types of a scene that may bind it (a type binds itself)."""
        return self._merged("_kinds")

    def accepts(self, param_type: str, entity_type: str) -> bool:
        return entity_type == param_type or entity_type in self.kinds.get(param_type, ())


REGISTRY: dict[str, SkillSet] = {}
"""Domain name -> its skill set (filled when a domain's module is imported)."""


class NoSkills(LookupError):
    """No skill module for a domain."""


def domain_modules() -> tuple[str, ...]:
    """The domains that have a skill module here."""
    return tuple(sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_")))


def skills_for(domain: str) -> SkillSet:
    """The skill set of a domain (importing ``logos_talos.skills.<domain>``)."""
    if domain not in REGISTRY:
        if domain not in domain_modules():
            raise NoSkills(f"no skill module for the domain {domain!r} (logos_talos/skills/{domain}.py); "
                           f"known: {', '.join(domain_modules())}")
        importlib.import_module(f"{__name__}.{domain}")
    if domain not in REGISTRY:
        raise NoSkills(f"logos_talos.skills.{domain} registers no SkillSet({domain!r})")
    return REGISTRY[domain]


def check_domain(model: DomainModel, skills: SkillSet, source: str = "the domain") -> list[str]:
    """Every mismatch between a domain model and a skill set, one line each naming both sides.

    Every schema needs a skill with the same parameter types, every skill a schema, and every
    predicate the schemas use a sensor.
    """
    problems: list[str] = []
    registered = skills.skills
    for schema in model.schemas:
        skill = registered.get(schema.name)
        if skill is None:
            problems.append(f"schema {schema.name} of {source} has no skill in logos_talos.skills.{skills.domain}")
            continue
        types = tuple(p.type for p in schema.parameters)
        if types != skill.params:
            problems.append(f"schema {schema.name} of {source} takes ({', '.join(types)}) but its skill in "
                            f"{skill.module} takes ({', '.join(skill.params)})")
    schemas = {s.name for s in model.schemas}
    for name, skill in sorted(registered.items()):
        if name not in schemas:
            problems.append(f"skill {name} in {skill.module} has no schema in {source}")
    used = {f.predicate for s in model.schemas for f in (*s.requires, *s.requires_not, *s.causes, *s.deletes)}
    used |= {p.name for p in model.predicates}
    sensors = skills.sensors
    for predicate in sorted(used - set(sensors)):
        problems.append(f"predicate {predicate} of {source} has no sensor in logos_talos.skills.{skills.domain}")
    for name, skill in sorted(registered.items()):
        for predicate in skill.senses:
            if predicate not in sensors:
                problems.append(f"skill {name} in {skill.module} senses {predicate}, which has no sensor")
    types = {t.name for t in model.types}
    for concept, kind in sorted(skills.bodies.items()):
        if concept not in types:
            problems.append(f"body kind {concept} in {type(kind).__module__} is no type of {source}")
    return problems
