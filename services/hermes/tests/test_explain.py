"""Plans and explanations in English, one sentence per causal link."""

from __future__ import annotations

import msgspec

import pytest

from logos_hermes.explain import explain, explain_plan
from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_shared.plans import GOAL, INIT, CausalLink, NotOrdered, Plan, PlanStep, StepNotNeeded


@pytest.fixture(scope="module")
def plan(domain_model) -> Plan:
    from logos_sophia.planning import PlanFound, solve

    result = solve(domain_model, Goal(facts=(Fact("in", ("red_block", "target_bin")),)), time_limit=30)
    assert isinstance(result, PlanFound)
    return result.plan


def test_one_sentence_per_causal_link(plan):
    sentences = explain_plan(plan)
    assert len(sentences) == len(plan.causal_links)
    for link in plan.causal_links:
        producer = "Initially" if link.producer == INIT else plan.steps[link.producer].signature
        consumer = "the goal" if link.consumer == GOAL else plan.steps[link.consumer].signature
        assert any(s.startswith(producer) and consumer in s for s in sentences), link


def test_the_example_sentence():
    steps = (PlanStep(0, "Grasp", ("gripper", "red_block", "table")),
             PlanStep(1, "Release", ("gripper", "red_block", "target_bin")))
    links = (CausalLink(0, Fact("holding", ("gripper", "red_block")), 1),
             CausalLink(1, Fact("in", ("red_block", "target_bin")), GOAL),
             CausalLink(INIT, Fact("on", ("red_block", "table")), 0))
    sentences = explain_plan(Plan(steps=steps, causal_links=links))
    assert "Grasp(gripper, red_block, table) makes the gripper hold the red block, which " \
           "Release(gripper, red_block, target_bin) needs." in sentences
    assert "Release(gripper, red_block, target_bin) puts the red block in the target bin, which the goal " \
           "requires." in sentences
    assert "Initially the red block is on the table, which Grasp(gripper, red_block, table) needs." in sentences


def test_why_this_step(plan):
    from logos_sophia.planning import explain_step

    release = next(i for i, s in enumerate(plan.steps) if s.schema == "Release")
    grasp = next(i for i, s in enumerate(plan.steps) if s.schema == "Grasp")
    answer = explain_step(plan, grasp)
    sentences = explain(plan, answer)
    assert len(sentences) == len(answer.chain)
    assert sentences[0].startswith(plan.steps[grasp].signature)
    assert sentences[-1].endswith("which the goal requires.")
    assert any(plan.steps[release].signature in s for s in sentences)
    assert explain(plan, StepNotNeeded(step=0, label="x")) == [
        f"{plan.steps[0].signature} is not needed: nothing the goal depends on comes from it."]


def test_why_before(plan):
    from logos_sophia.planning import explain_order

    grasp = next(i for i, s in enumerate(plan.steps) if s.schema == "Grasp")
    release = next(i for i, s in enumerate(plan.steps) if s.schema == "Release")
    answer = explain_order(plan, grasp, release)
    sentences = explain(plan, answer)
    assert sentences[0].startswith(f"{plan.steps[grasp].signature} must come before")
    assert "hold the red block" in " ".join(sentences)
    no = explain(plan, NotOrdered(before=release, after=grasp, labels=("a", "b")))
    assert no == [f"{plan.steps[release].signature} need not precede {plan.steps[grasp].signature}: no causal "
                  "link or threat forces that order."]


def test_threat_orderings_are_explained(plan):
    from logos_hermes.explain import Renderer

    r = Renderer(plan)
    threats = [(o, reason) for o in plan.orderings for reason in o.reasons if reason.kind == "threat"]
    assert threats
    o, reason = threats[0]
    text = r.reason(o.before, o.after, reason)
    assert plan.steps[reason.threat].signature in text and "makes it false that" in text
    assert "must come" in text


def _counterfactual(domain_model):
    from logos_shared import records
    from logos_shared.ontology import default_domain_path, load_domain
    from logos_sophia import counterfactual

    uuids = records.domain_uuids(load_domain(default_domain_path()).upsert_nodes)
    return counterfactual, counterfactual.Citer(uuids, (s.name for s in domain_model.schemas))


def test_why_rather_than_in_english(domain_model):
    from logos_sophia.planning import solve

    cf, citer = _counterfactual(domain_model)
    goal = Goal(facts=(Fact("in", ("red_block", "target_bin")),))
    plan = solve(domain_model, goal, quality="small-optimal").plan
    other = cf.compare_alternative(domain_model, goal, plan, 0, cf.ground_step(
        domain_model, "MoveToPreGrasp(gripper, home, blue_block)"), plan_id="8c7a4d0e-0000-4000-8000-000000000001", citer=citer)
    text = " ".join(explain(plan, other))
    assert "rather than MoveToPreGrasp(gripper, home, blue_block)" in text and "costs 5, more than 4" in text
    assert "MoveToPreGrasp(gripper, home, red_block) moves the gripper" in text or "red block" in text
    assert "MoveToPreGrasp(gripper, home, blue_block) does not" in text
    assert all(c.uuid in text for c in other.cites)
    # without the firm grasp, the replaced grasp of the red block was the only way to pick it up
    no_firm = msgspec.structs.replace(domain_model, schemas=tuple(
        s for s in domain_model.schemas if s.name != "GraspFirmly"))
    dead_end = cf.compare_alternative(no_firm, goal, plan, 1, cf.ground_step(
        no_firm, "Grasp(gripper, blue_block, table)"), plan_id="8c7a4d0e-0000-4000-8000-000000000001", citer=citer)
    assert "cannot take the place of" in explain(plan, dead_end)[0]


def test_why_no_plan_and_what_if_in_english(domain_model):
    cf, citer = _counterfactual(domain_model)
    stuck = cf.explain_no_plan(domain_model, Goal(facts=(Fact("in", ("red_block", "target_bin")),
                                                         Fact("holding", ("gripper", "red_block")))), citer=citer)
    text = " ".join(explain(None, stuck))
    assert text.startswith("No plan reaches a state where") and "together" in text and "Giving up that" in text
    assert all(c.uuid in text for c in stuck.cites)
    supposed = cf.what_if(domain_model, Goal(facts=(Fact("in", ("blue_block", "target_bin")),)),
                          [Fact("in", ("blue_block", "target_bin"))], [], citer=citer)
    sentences = explain(None, supposed)
    assert sentences[0].startswith("If the blue block") and "no step" in sentences[0]
    assert "nothing was executed or written" in sentences[1]
