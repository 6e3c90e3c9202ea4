"""What a page may ask of the dashboard, and how each question is answered through the services.

Every request from a page is one tagged JSON message (`PageRequest`), decoded once; every answer
is a tagged message too: the services' own replies where they fit (hermes's clarification, hcg-store's
search hits and subgraphs), the dashboard's where they do not. Free of transport: `bus` is anything
with the typed ``call`` of `logos_shared.bus.Bus`.
"""

from __future__ import annotations

from typing import Annotated, Any, Protocol

import msgspec

from logos_shared import records
from logos_shared.errors import NotFound
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import hermes, sophia
from logos_shared.messages.base import Message
from logos_shared.records.facts import HAS_STATE, is_current

PARSE_TIMEOUT_S = 30.0
"""The first parse after the HCG changed reads hermes's world again from hcg-store."""

Text = Annotated[str, msgspec.Meta(min_length=1, max_length=1000)]
Id = Annotated[str, msgspec.Meta(min_length=1, max_length=200)]
StepIndex = Annotated[int, msgspec.Meta(ge=0, le=10_000)]


class Calls(Protocol):
    def call(self, endpoint: Any, request: Any, *, timeout: float | None = None) -> Any: ...


# from the page -------------------------------------------------------------------------------
class SendRequest(Message, tag="request"):
    """A sentence for hermes; with the answers to its clarifying questions, and whether the user
    confirmed a goal hermes was not sure of."""

    utterance: Text
    choices: Annotated[tuple[hermes.Choice, ...], msgspec.Meta(max_length=16)] = ()
    """The answers to hermes's clarifying questions about `utterance`, in the order asked."""
    confirmed: bool = False


class AskWhy(Message, tag="why"):
    """Why is step `step` of the plan in it; with `before`: why must it come before step `before`."""

    plan_id: Id
    step: StepIndex
    before: StepIndex | None = None


class SearchHcg(Message, tag="search"):
    text: Text


class ExploreNode(Message, tag="neighbourhood"):
    uuid: Id


class EntityHistoryRequest(Message, tag="history"):
    entity: Id


PageRequest = SendRequest | AskWhy | SearchHcg | ExploreNode | EntityHistoryRequest
PAGE_REQUEST = msgspec.json.Decoder(PageRequest)


# to the page ---------------------------------------------------------------------------------
class GoalStarted(Message, tag="goal_started"):
    """sophia accepted the goal; its stages follow on the live stream."""

    goal_id: str
    queue_position: int
    parsed: hermes.ParsedGoal


class NeedsConfirmation(Message, tag="needs_confirmation"):
    """hermes is not sure the sentence means this goal: the page asks the user first."""

    parsed: hermes.ParsedGoal


class WhyAnswer(Message, tag="why_answer"):
    plan_id: str
    sentences: tuple[str, ...]


class EntityHistory(Message, tag="entity_history"):
    """What the HCG says of an entity's states, and what the dashboard saw them become."""

    entity: str
    uuid: str
    current: tuple[str, ...]
    """The states that hold now (``HAS_STATE {current: true}``)."""
    earlier: tuple[str, ...]
    """States the entity held and no longer holds."""
    seen: tuple[dict, ...] = ()
    """Its states as the goals' stages observed them since the dashboard started, oldest first."""


class Actions:
    """Answers the pages' requests through the services."""

    def __init__(self, bus: Calls, history=lambda entity: []) -> None:
        self.bus = bus
        self._history = history

    def answer(self, request: PageRequest) -> Message:
        if isinstance(request, SendRequest):
            return self.send(request)
        if isinstance(request, AskWhy):
            return self.why(request)
        if isinstance(request, SearchHcg):
            return self.bus.call(hcg.SEARCH, hcg.Search(text=request.text, limit=10))
        if isinstance(request, ExploreNode):
            return self.bus.call(hcg.GET_NEIGHBOURHOOD, hcg.GetNeighbourhood(uuid=request.uuid))
        return self.entity_history(request.entity)

    def send(self, request: SendRequest) -> Message:
        """Parse the sentence (with its answers) and start the goal, unless hermes asks or declines."""
        if request.choices:
            reply = self.bus.call(hermes.ANSWER, hermes.Answer(utterance=request.utterance, choices=request.choices),
                                  timeout=PARSE_TIMEOUT_S)
        else:
            reply = self.bus.call(hermes.PARSE, hermes.Parse(utterance=request.utterance), timeout=PARSE_TIMEOUT_S)
        if not isinstance(reply, hermes.ParsedGoal):
            return reply
        if reply.needs_confirmation and not request.confirmed:
            return NeedsConfirmation(parsed=reply)
        accepted = self.bus.call(sophia.ACHIEVE, sophia.Achieve(goal=reply.goal, request=request.utterance))
        return GoalStarted(goal_id=accepted.goal_id, queue_position=accepted.queue_position, parsed=reply)

    def why(self, request: AskWhy) -> WhyAnswer:
        if request.before is None:
            reply = self.bus.call(sophia.EXPLAIN_STEP, sophia.ExplainStep(plan_id=request.plan_id, step=request.step))
        else:
            reply = self.bus.call(sophia.EXPLAIN_ORDER, sophia.ExplainOrder(
                plan_id=request.plan_id, before=request.step, after=request.before))
        text = self.bus.call(hermes.EXPLAIN, hermes.Explain(plan=reply.plan, answer=reply.answer))
        return WhyAnswer(plan_id=request.plan_id, sentences=text.sentences)

    def entity_history(self, name: str) -> EntityHistory:
        found = self.bus.call(hcg.GET_ENTITIES, hcg.GetEntities())
        uuid = next((e.uuid for e in records.entities(found.nodes, found.rels) if e.name == name), None)
        if uuid is None:
            raise NotFound(f"no entity named {name!r} in the world", entity=name)
        around = self.bus.call(hcg.GET_NEIGHBOURHOOD, hcg.GetNeighbourhood(uuid=uuid))
        current, earlier = owned_states(uuid, around.nodes, around.rels)
        return EntityHistory(entity=name, uuid=uuid, current=current, earlier=earlier,
                             seen=tuple(self._history(name)))


def owned_states(uuid: str, nodes, rels) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(holding now, held before) of the State nodes the entity `uuid` owns among the records."""
    by_uuid = {n.uuid: n for n in nodes}
    current, earlier = set(), set()
    for rel in rels:
        if rel.type == HAS_STATE and rel.start == uuid and rel.end in by_uuid:
            (current if is_current(rel) else earlier).add(str(records.fact_of(by_uuid[rel.end])))
    return tuple(sorted(current)), tuple(sorted(earlier - current))
