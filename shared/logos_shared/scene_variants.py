"""Physical variants of a domain's default scene (``ontology/domains/<name>/scene_variants.toml``).

A variant names, by entity, the graph properties that differ from the default scene (``scene.ttl``):
the demo writes them into the HCG, and talos's tests and benchmarks build the same scene from them.
"""

from __future__ import annotations

import functools
import tomllib
from collections.abc import Iterable, Mapping

from logos_shared.graph import NodeRecord
from logos_shared.ontology import default_domain_path

Variant = Mapping[str, Mapping[str, float]]
"""Entity name -> property name -> value."""

FILE = "scene_variants.toml"


class UnknownVariant(KeyError):
    """No variant of that name in the domain."""


@functools.lru_cache(maxsize=8)
def variants(domain: str = "pick_and_place") -> dict[str, Variant]:
    """Every variant of a domain's scene, by name (none when the domain has no such file)."""
    path = default_domain_path(domain) / FILE
    if not path.exists():
        return {}
    with path.open("rb") as f:
        return tomllib.load(f)


def variant(name: str, domain: str = "pick_and_place") -> Variant:
    known = variants(domain)
    if name not in known:
        raise UnknownVariant(f"no scene variant {name!r} in {domain}; known: {', '.join(sorted(known))}")
    return known[name]


def with_variant(nodes: Iterable[NodeRecord], changes: Variant) -> tuple[NodeRecord, ...]:
    """The nodes that the variant changes, with their properties changed (the others are left out)."""
    out = []
    for node in nodes:
        name = node.properties.get("name")
        if name in changes:
            out.append(NodeRecord(node.uuid, node.labels, {**node.properties, **changes[name]}))
    missing = set(changes) - {n.properties.get("name") for n in out}
    if missing:
        raise UnknownVariant(f"the variant names entities the scene does not have: {', '.join(sorted(missing))}")
    return tuple(out)
