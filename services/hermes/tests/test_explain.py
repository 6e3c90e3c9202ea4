"""Plans and explanations in English, one sentence per causal link."""

from __future__ import annotations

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
