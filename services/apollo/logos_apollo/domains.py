"""Loading a domain into the HCG, checked first against talos's skills.

`load_checked` reads a domain folder (with its imports), asks talos whether every schema has a skill,
every skill a schema and every predicate a sensor, and commits the domain only when all agree and the
validator accepts it: a mismatch or a rejection loads nothing. The domain's scene replaces the world's
current states: a fact of an earlier domain or scene that the scene does not state stops being current.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from logos_shared import records
from logos_shared.bus import Bus
from logos_shared.domains import DomainError, DomainFolder, resolve
from logos_shared.errors import BadRequest, LogosError
from logos_shared.graph import GraphChange
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import talos
from logos_shared.ontology import load_domain


class DomainMismatch(BadRequest):
    """The domain's schemas or predicates and talos's skills or sensors disagree, or its default scene
    cannot be built (bodies in one place, out of reach)."""

    def __init__(self, domain: str, problems: tuple[str, ...]) -> None:
        lines = "\n  ".join(problems)
        super().__init__(f"the domain {domain} does not fit talos's skills, sensors or physics; nothing loaded:"
                         f"\n  {lines}",
                         domain=domain, problems="; ".join(problems))
        self.problems = problems


class DomainRejected(LogosError):
    """The validator rejected the domain's records; nothing was loaded."""

    def __init__(self, domain: str, violations: tuple) -> None:
        super().__init__(f"the HCG rejected the domain {domain}: {len(violations)} violation(s); nothing loaded")
        self.violations = violations


@dataclass(frozen=True)
class Loaded:
    name: str
    change: GraphChange
    reply: hcg.Committed
    checked: talos.DomainChecked


def read(domain: str | Path) -> tuple[str, DomainFolder | None, GraphChange]:
    """(name, folder, change) of a domain name, a domain folder or a single Turtle file."""
    path = Path(domain)
    if path.suffix == ".ttl":
        if not path.is_file():
            raise DomainError("no such Turtle file", file=path)
        return path.stem, None, load_domain(path)
    folder = resolve(path if path.is_dir() else str(domain))
    return folder.name, folder, load_domain(folder.path)


def check(bus: Bus, name: str, folder: DomainFolder | None, change: GraphChange) -> talos.DomainChecked:
    """Talos's verdict on the domain's schemas and predicates; raises `DomainMismatch` on any problem."""
    model = records.domain_model(change.upsert_nodes, change.upsert_rels, name)
    source = str(folder.path) if folder is not None else name
    scene_file = folder.scene_file if folder is not None else None
    request = talos.CheckDomain(domain=name, model=model, source=source, scene_nodes=change.upsert_nodes,
                                scene_rels=change.upsert_rels, scene_source=str(scene_file or source))
    checked = bus.call(talos.CHECK_DOMAIN, request, timeout=30)
    if checked.problems:
        raise DomainMismatch(name, checked.problems)
    return checked


def _replacing_current(bus: Bus, change: GraphChange) -> GraphChange:
    graph = bus.call(hcg.GET_ENTITIES, hcg.GetEntities())
    uuids = {e.name: e.uuid for e in records.entities(graph.nodes, graph.rels) if not e.scope}
    before = bus.call(hcg.GET_CURRENT_STATE, hcg.GetCurrentState()).facts
    return records.replacing_current(change, before, uuids)


def load_checked(bus: Bus, domain: str | Path, reason: str = "") -> Loaded:
    """Check the domain against talos's skills, then commit it; raises when nothing was loaded."""
    name, folder, change = read(domain)
    checked = check(bus, name, folder, change)
    change = _replacing_current(bus, change)
    reply = bus.call(hcg.COMMIT, hcg.Commit(change=change, reason=reason or f"ontology load {name}"), timeout=60)
    if isinstance(reply, hcg.Rejected):
        raise DomainRejected(name, reply.violations)
    return Loaded(name, change, reply, checked)
