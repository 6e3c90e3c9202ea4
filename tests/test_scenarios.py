"""Demo scenarios registered per domain, in its folder: read as typed values and consistent with the
domain they belong to."""

from __future__ import annotations

import pytest

from logos_shared import records
from logos_shared.domains import DomainError, domain_names
from logos_shared.facts import Fact
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.scenarios import JointRange, all_scenarios, domain_scenarios


def test_the_pick_and_place_scenarios_are_its_own_typed_values():
    scenarios = all_scenarios()
    assert {"pick-and-place", "obstacle", "surprise", "tower", "fill-bin", "impossible", "service-down"} <= set(scenarios)
    tower = scenarios["tower"]
    assert tower.domain == "pick_and_place"
    assert [str(g) for g in tower.setup] == ["on(green_block, red_block)"]
    assert tower.expect.facts == (Fact("on", ("red_block", "blue_block")), Fact("on", ("blue_block", "green_block")))
    assert not scenarios["impossible"].expect.achieved
    assert scenarios["service-down"].disturbance.stop
    assert scenarios["surprise"].disturbance.push.body == "red_block"
    (pillar,) = scenarios["obstacle"].entities
    assert pillar.kind == "Obstacle" and pillar.size == (0.08, 0.08, 0.25)


@pytest.mark.parametrize("domain", domain_names())
def test_every_scenario_speaks_of_its_domains_predicates_and_entities(domain):
    change = load_domain(default_domain_path(domain))
    model = records.domain_model(change.upsert_nodes, change.upsert_rels, domain)
    predicates = {p.name for p in model.predicates}
    names = {e.name for e in model.entities}
    for scenario in domain_scenarios(domain):
        known = names | {e.name for e in scenario.entities}
        facts = [*scenario.goal.facts, *scenario.goal.facts_not, *scenario.expect.facts,
                 *(f for g in scenario.setup for f in g.facts)]
        for fact in facts:
            assert fact.predicate in predicates, f"{scenario.name}: {fact}"
            if scenario.expect.achieved:
                assert set(fact.args) <= known, f"{scenario.name}: {fact}"


def test_a_malformed_scenario_names_the_file_and_the_scenario(tmp_path):
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "domain.toml").write_text('name = "broken"\n')
    (folder / "scenarios.toml").write_text('[[scenarios]]\nname = "odd"\nsummary = "s"\nrequest = "r"\n'
                                           'goal = "in(a, b"\n')
    with pytest.raises(DomainError) as caught:
        domain_scenarios(folder)
    assert caught.value.file.endswith("scenarios.toml") and caught.value.item == "odd"
    assert "not a fact" in str(caught.value)
    (folder / "scenarios.toml").write_text('[[scenarios]]\nname = "odd"\nsummary = "s"\nrequest = "r"\n'
                                           'goal = "in(a, b)"\nexpected = 1\n')
    with pytest.raises(DomainError, match="malformed scenarios.*expected"):
        domain_scenarios(folder)


def test_a_joint_range_bounds_what_it_names():
    assert JointRange(min=0.1).holds(0.12) and not JointRange(min=0.1).holds(0.05)
    assert JointRange(max=0.01).holds(0.0) and not JointRange(max=0.01).holds(0.02)


@pytest.fixture(scope="module")
def parsers():
    """A hermes parser per domain, on the domain's own records (in-process search, no services)."""
    from logos_hermes.model import LocalIndex, default_model
    from logos_hermes.parser import Parser
    from logos_hermes.world import World

    model = default_model()
    made = {}

    def parser(domain: str) -> Parser:
        if domain not in made:
            change = load_domain(default_domain_path(domain))
            nodes, rels = list(change.upsert_nodes), list(change.upsert_rels)
            world = World.from_records(nodes, rels, records.domain_model(nodes, rels, domain))
            made[domain] = Parser(world, model, LocalIndex(model, [n for n in nodes if {"Entity", "Concept"} & set(n.labels)]))
        return made[domain]

    return parser


@pytest.mark.parametrize("name", [s.name for s in all_scenarios().values() if s.expect.achieved])
def test_every_achievable_scenarios_request_reads_as_its_goal(parsers, name):
    from logos_shared.messages.hermes import ParsedGoal

    scenario = all_scenarios()[name]
    parsed = parsers(scenario.domain).parse(scenario.request)
    assert isinstance(parsed, ParsedGoal), parsed
    assert set(parsed.goal.facts) == set(scenario.goal.facts) and not parsed.goal.facts_not
