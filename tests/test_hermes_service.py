"""hermes across processes: requests in English parsed against the live HCG (hcg-store on the real Neo4j
and Milvus Lite, the domain loaded with `logos ontology load`), and plans explained in English."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from logos_hermes.evaluation import check, load_requests
from logos_shared.domain import Goal
from logos_shared.errors import BadRequest, Unavailable
from logos_shared.facts import Fact
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import hermes as msg
from logos_shared.plans import INIT, GOAL

pytestmark = pytest.mark.stack

REQUESTS = Path(__file__).resolve().parent / "data" / "requests.toml"


@pytest.fixture(scope="module")
def loaded(config, hcg_services, talos_proc):
    result = subprocess.run([sys.executable, "-m", "logos_apollo.cli", "ontology", "load"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.fixture()
def hermes(loaded, spawn):
    return spawn(["-m", "logos_hermes.node"], "hermes", timeout=90)


def parse(bus, text: str):
    return bus.call(msg.PARSE, msg.Parse(utterance=text), timeout=20)


def test_the_request_set_over_the_bus(bus, hermes):
    entries = load_requests(REQUESTS, "tuning")
    assert len(entries) >= 90
    failures = [f"{e['text']!r}: {p}" for e in entries if (p := check(e, parse(bus, e["text"])))]
    assert not failures, "\n".join(failures)


def test_a_clarification_is_answered_by_the_typed_follow_up(bus, hermes):
    text = "move the block"
    asked = parse(bus, text)
    assert isinstance(asked, msg.Clarification) and asked.words == "the block"
    where = bus.call(msg.ANSWER, msg.Answer(utterance=text, choices=(msg.Choice("the block", "blue_block"),)),
                     timeout=20)
    assert isinstance(where, msg.Clarification) and where.words == "where" and "table" in where.candidates
    done = bus.call(msg.ANSWER, msg.Answer(utterance=text, choices=(msg.Choice("the block", "blue_block"),
                                                                    msg.Choice("where", "table"))), timeout=20)
    assert isinstance(done, msg.ParsedGoal) and done.goal.facts == (Fact("on", ("blue_block", "table")),)
    with pytest.raises(BadRequest, match="not one of the choices"):
        bus.call(msg.ANSWER, msg.Answer(utterance=text, choices=(msg.Choice("the block", "camera"),)), timeout=20)


def test_grounding_evidence_and_typed_outcomes(bus, hermes):
    result = parse(bus, "place the crimson cube into the bin")
    assert isinstance(result, msg.ParsedGoal)
    assert result.goal == Goal(facts=(Fact("in", ("red_block", "target_bin")),))
    assert {(ev.words, ev.how) for ev in result.evidence} >= {("crimson", "colour"), ("cube", "synonym")}
    ambiguous = parse(bus, "put the block in the bin")
    assert isinstance(ambiguous, msg.Clarification) and len(ambiguous.candidates) == 3
    missing = parse(bus, "put the red block in the mug")
    assert isinstance(missing, msg.NotFoundInWorld) and "Cup" in missing.missing[0].reason
    off = parse(bus, "tell me a joke")
    assert isinstance(off, msg.Declined) and off.reason == "off_topic"


def test_a_word_only_its_meaning_grounds_is_found_by_milvus_search(bus, hermes):
    """"flat support" is no name, colour or lexicon word: only the Surface concept's embedding in Milvus
    (hcg-store's SEARCH) grounds it, to the one Surface in the world, the table."""
    from logos_hermes.model import default_model
    from logos_hermes.parser import Parser
    from logos_hermes.world import World

    request = "put the red block on the flat support"
    result = parse(bus, request)
    assert isinstance(result, msg.ParsedGoal), result
    assert result.goal == Goal(facts=(Fact("on", ("red_block", "table")),))
    assert ("flat support", "Surface", "embedding") in {(ev.words, ev.node, ev.how) for ev in result.evidence}
    # the same parser without semantic search cannot ground it
    model = bus.call(hcg.GET_DOMAIN_MODEL, hcg.GetDomainModel(), timeout=10).model
    graph = bus.call(hcg.GET_ENTITIES, hcg.GetEntities(), timeout=10)
    blind = Parser(World.from_records(graph.nodes, graph.rels, model), default_model(), None).parse(request)
    assert isinstance(blind, msg.NotFoundInWorld) and blind.missing[0].words == "the flat support"

    unknown = parse(bus, "put the widget in the bin")
    assert isinstance(unknown, msg.NotFoundInWorld)
    assert "nearest:" in unknown.missing[0].reason  # hcg-store's SEARCH was asked, and found nothing close


def test_explanation_names_every_causal_link(bus, hermes):
    from logos_sophia.planning import PlanFound, explain_step, solve

    model = bus.call(hcg.GET_DOMAIN_MODEL, hcg.GetDomainModel(), timeout=10).model
    goal = parse(bus, "put the red block in the bin and the blue one too")
    assert isinstance(goal, msg.ParsedGoal)
    found = solve(model, goal.goal, time_limit=30)
    assert isinstance(found, PlanFound)
    plan = found.plan
    text = bus.call(msg.EXPLAIN, msg.Explain(plan=plan), timeout=10)
    assert isinstance(text, msg.ExplanationText)
    assert len(text.sentences) == len(plan.causal_links)
    for link in plan.causal_links:
        producer = "Initially" if link.producer == INIT else plan.steps[link.producer].signature
        consumer = "the goal" if link.consumer == GOAL else plan.steps[link.consumer].signature
        assert any(s.startswith(producer) and consumer in s for s in text.sentences), link
    release = next(i for i, s in enumerate(plan.steps) if s.schema == "Release")
    why = bus.call(msg.EXPLAIN, msg.Explain(plan=plan, answer=explain_step(plan, release)), timeout=10)
    assert why.sentences[-1].endswith("which the goal requires.")


def test_answers_about_a_goal_cross_the_bus_without_a_plan(bus, hermes):
    from logos_sophia import counterfactual

    reply = bus.call(hcg.GET_DOMAIN_MODEL, hcg.GetDomainModel(), timeout=10)
    citer = counterfactual.Citer(reply.uuids, (s.name for s in reply.model.schemas))
    stuck = counterfactual.explain_no_plan(reply.model, Goal(facts=(Fact("in", ("red_block", "target_bin")),
                                                                    Fact("holding", ("gripper", "red_block")))),
                                           citer=citer)
    text = bus.call(msg.EXPLAIN, msg.Explain(answer=stuck), timeout=10)
    assert text.sentences[0].startswith("No plan reaches a state where the red block is in the target bin")
    assert reply.uuids["red_block"] in text.sentences[-1]  # the entity's own HCG node, cited


def test_hermes_without_hcg_store_replies_unavailable(lonely):
    """Started where no hcg-store answers, hermes still comes up and says why it cannot parse."""
    bus = lonely("logos_hermes.node", "hermes")
    with pytest.raises(Unavailable, match="hcg-store"):
        bus.call(msg.PARSE, msg.Parse(utterance="put the red block in the bin"), timeout=20)
