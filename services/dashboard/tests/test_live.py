"""The dashboard's live picture and its answers to the page, as pure logic: the bus is a recorder of
calls that replies from a table (the real services are exercised by tests/test_dashboard.py)."""

from __future__ import annotations

import queue

import msgspec
import pytest

from logos_dashboard.actions import (
    PAGE_REQUEST, Actions, GoalStarted, NeedsConfirmation, SendRequest, owned_states,
)
from logos_dashboard.live import LiveView
from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_shared.graph import NodeRecord, RelRecord
from logos_shared.errors import NotFound
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import hermes, sophia
from logos_shared.records import state_node

RED_IN_BIN = Fact("in", ("red_block", "target_bin"))


def progress(stage: str, goal_id: str = "g1", **extra) -> sophia.Progress:
    return sophia.Progress(goal_id=goal_id, stage=stage, message=stage, **extra)


def drain(page: queue.Queue) -> list[tuple[str, object]]:
    out = []
    while not page.empty():
        news = page.get_nowait()
        out.append((news.kind, news.data))
    return out


def test_a_page_that_connects_later_gets_the_goal_so_far_then_the_news():
    live = LiveView()
    live.progress(progress("received"))
    live.progress(progress("planned", plan_id="p1"))
    page = live.connect()
    (kind, goal), = drain(page)
    assert kind == "goal" and [s["stage"] for s in goal["stages"]] == ["received", "planned"]
    live.progress(progress("received", goal_id="g2"))
    assert drain(page) == [("progress", msgspec.to_builtins(progress("received", goal_id="g2")))]
    assert [s["stage"] for s in live.snapshot()["goal"]["stages"]] == ["received"]  # a new goal, a new list


def test_a_page_too_far_behind_is_dropped_not_waited_for(monkeypatch):
    monkeypatch.setattr("logos_dashboard.live.PAGE_QUEUE", 2)
    live = LiveView()
    slow = live.connect()
    for stage in ("received", "state", "chain"):
        live.progress(progress(stage))
    assert slow.qsize() == 2 and live._pages == []


def test_an_entitys_history_keeps_each_change_once():
    live = LiveView()
    on_table = (Fact("on", ("red_block", "table")),)
    live.progress(progress("state", facts=on_table))
    live.progress(progress("executed", step=0, facts=on_table))
    live.progress(progress("executed", step=3, facts=(RED_IN_BIN,)))
    seen = live.history("red_block")
    assert [(s["stage"], s["facts"]) for s in seen] == [("state", ["on(red_block, table)"]),
                                                        ("executed", ["in(red_block, target_bin)"])]
    assert [s["facts"] for s in live.history("target_bin")] == [["in(red_block, target_bin)"]]


class Replies:
    """Answers each endpoint from a table and records what was asked."""

    def __init__(self, **by_verb) -> None:
        self.by_verb, self.asked = by_verb, []

    def call(self, endpoint, request, *, timeout=None):
        self.asked.append((endpoint.verb, request))
        return self.by_verb[endpoint.verb]


PARSED = hermes.ParsedGoal(goal=Goal(facts=(RED_IN_BIN,)), text=str(RED_IN_BIN), confidence=0.9,
                           needs_confirmation=False)


def test_a_sentence_becomes_a_goal_unless_hermes_asks_or_is_unsure():
    bus = Replies(parse=PARSED, achieve=sophia.AchieveAccepted(goal_id="g1"))
    started = Actions(bus).answer(SendRequest(utterance="put the red block in the bin"))
    assert started == GoalStarted(goal_id="g1", queue_position=0, parsed=PARSED)
    assert [v for v, _ in bus.asked] == ["parse", "achieve"]

    question = hermes.Clarification(question="which block?", words="the block",
                                    candidates=("red_block", "blue_block"))
    bus = Replies(parse=question)
    assert Actions(bus).answer(SendRequest(utterance="put the block in the bin")) is question
    assert [v for v, _ in bus.asked] == ["parse"]

    unsure = msgspec.structs.replace(PARSED, confidence=0.4, needs_confirmation=True)
    bus = Replies(parse=unsure, achieve=sophia.AchieveAccepted(goal_id="g2"))
    assert Actions(bus).answer(SendRequest(utterance="red to bin")) == NeedsConfirmation(parsed=unsure)
    assert isinstance(Actions(bus).answer(SendRequest(utterance="red to bin", confirmed=True)), GoalStarted)


def test_the_answer_to_a_question_goes_back_to_hermes_with_the_sentence():
    choice = hermes.Choice(words="the block", entity="blue_block")
    bus = Replies(answer=PARSED, achieve=sophia.AchieveAccepted(goal_id="g1"))
    started = Actions(bus).answer(SendRequest(utterance="put the block in the bin", choices=(choice,)))
    assert isinstance(started, GoalStarted)
    assert bus.asked[0] == ("answer", hermes.Answer(utterance="put the block in the bin", choices=(choice,)))


def test_page_requests_are_typed_and_bounded():
    assert PAGE_REQUEST.decode(b'{"type": "why", "plan_id": "p", "step": 2}').step == 2
    for bad in (b'{"type": "shell", "cmd": "rm"}', b'{"type": "why", "plan_id": "p", "step": -1}',
                b'{"type": "request", "utterance": ""}', b'{"type": "search", "text": "x", "extra": 1}',
                b'not json'):
        with pytest.raises(ValueError):
            PAGE_REQUEST.decode(bad)


def test_an_entity_owns_what_holds_now_and_what_it_held_before():
    on_table, held = state_node(Fact("on", ("red_block", "table"))), state_node(Fact("holding", ("gripper", "red_block")))
    in_bin = state_node(RED_IN_BIN)
    block = NodeRecord("b", ("Entity",), {"name": "red_block"})
    rels = [RelRecord("HAS_STATE", "b", in_bin.uuid, {"current": True}),
            RelRecord("HAS_STATE", "b", on_table.uuid, {"current": False}),
            RelRecord("HAS_STATE", "gripper", held.uuid, {"current": True})]
    assert owned_states("b", [block, on_table, held, in_bin], rels) == (("in(red_block, target_bin)",),
                                                                       ("on(red_block, table)",))


def test_the_history_of_an_entity_the_world_lacks_is_not_found():
    bus = Replies(get_entities=hcg.Subgraph(nodes=()))
    with pytest.raises(NotFound, match="no entity named 'unicorn'"):
        Actions(bus).answer(PAGE_REQUEST.decode(b'{"type": "history", "entity": "unicorn"}'))
