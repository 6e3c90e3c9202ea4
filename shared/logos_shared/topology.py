"""The LOGOS process topology, as data: which services exist, how each starts, in which order."""

from __future__ import annotations

import importlib.util

import msgspec


class ServiceSpec(msgspec.Struct, frozen=True):
    """One LOGOS service process."""

    name: str
    module: str
    """The module whose ``main()`` runs the process (``python -m MODULE``)."""
    summary: str
    needs_neo4j: bool = False

    @property
    def installed(self) -> bool:
        return importlib.util.find_spec(self.module.rpartition(".")[0]) is not None and (
            importlib.util.find_spec(self.module) is not None
        )


SERVICES: tuple[ServiceSpec, ...] = (
    ServiceSpec("validator", "logos_validator.node", "SHACL validation of graph changes and plans"),
    ServiceSpec("hcg-store", "logos_hcg_store.node", "sole owner of Neo4j and Milvus", needs_neo4j=True),
    ServiceSpec("talos", "logos_talos.node", "the MuJoCo world: execute, simulate, observe"),
    ServiceSpec("hermes", "logos_hermes.node", "language: parse requests, explain proofs"),
    ServiceSpec("sophia", "logos_sophia.node", "planner, executor and imagination loop"),
    ServiceSpec("dashboard", "logos_dashboard.node", "the web dashboard, on loopback behind the home's UI token"),
)
"""In start order: each service's dependencies come before it."""

ROUTER_MODULE = "logos_shared.router"


def service(name: str) -> ServiceSpec:
    for spec in SERVICES:
        if spec.name == name:
            return spec
    raise KeyError(f"no such service: {name} (known: {', '.join(s.name for s in SERVICES)})")


def installed_services() -> tuple[ServiceSpec, ...]:
    """The services whose process entry point exists in this installation."""
    return tuple(s for s in SERVICES if s.installed)
