"""Fixtures for hermes's unit tests: the pick-and-place world from the domain file, the real embedding
model, and a parser with in-process semantic search (no services)."""

from __future__ import annotations


import pytest

from logos_shared.records import domain_model as read_domain_model
from logos_hermes.model import LocalIndex, default_model
from logos_hermes.parser import Parser
from logos_hermes.world import World
from logos_shared.ontology import default_domain_path, load_domain



@pytest.fixture(scope="session")
def records():
    change = load_domain(default_domain_path())
    return list(change.upsert_nodes), list(change.upsert_rels)


@pytest.fixture(scope="session")
def domain_model(records):
    nodes, rels = records
    return read_domain_model(nodes, rels, "pick_and_place")


@pytest.fixture(scope="session")
def world(records, domain_model) -> World:
    nodes, rels = records
    return World.from_records(nodes, rels, domain_model)


@pytest.fixture(scope="session")
def model():
    return default_model()


@pytest.fixture(scope="session")
def parser(world, model, records) -> Parser:
    nodes, _ = records
    index = LocalIndex(model, [n for n in nodes if {"Entity", "Concept"} & set(n.labels)])
    return Parser(world, model, index)


@pytest.fixture(scope="session")
def drawer_parser(model) -> Parser:
    """A parser on the drawer domain's world (its scene: red and blue blocks and the drawer)."""
    change = load_domain(default_domain_path("drawer"))
    nodes, rels = list(change.upsert_nodes), list(change.upsert_rels)
    world = World.from_records(nodes, rels, read_domain_model(nodes, rels, "drawer"))
    return Parser(world, model, LocalIndex(model, [n for n in nodes if {"Entity", "Concept"} & set(n.labels)]))
