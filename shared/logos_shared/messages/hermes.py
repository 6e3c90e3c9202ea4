"""Requests and replies of hermes (language): requests in English to goals, plans to English.

``PARSE`` turns an utterance into a formal goal over grounded HCG entities, or says why it cannot:
it asks which entity was meant (`Clarification`), says what does not exist (`NotFoundInWorld`), or
declines what is not a request the robot can act on (`Declined`). It never guesses: a goal below the
confidence threshold comes back with ``needs_confirmation=True``.

``ANSWER`` continues a request after a clarifying question: the same utterance with the user's
choices, each naming the words asked about and the entity chosen (not a new parse of other words).

``EXPLAIN`` renders a plan's causal links, or one of sophia's explanations, as English sentences.
"""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from logos_shared.domain import Goal
from logos_shared.messages.base import Endpoint, Message, health_endpoint
from logos_shared.plans import Explanation, Plan

SERVICE = "hermes"

GroundingHow = Literal["name", "colour", "type", "synonym", "embedding", "position", "pronoun", "default", "cue",
                       "choice"]
"""How words were tied to a node: its name, its colour property, its type (a Concept's name), a
synonym (of a colour, of a Concept, or from hermes's lexicon), embedding similarity, its position,
a pronoun's antecedent, the only entity that fits a role (``default``), a goal template's cue words,
or the user's answer to a clarifying question (``choice``)."""


class GroundingEvidence(msgspec.Struct, frozen=True):
    """Words of the utterance tied to an HCG node (an entity or a concept) or to a goal template."""

    words: str
    node: str
    """The entity or Concept name (or ``template:<name>`` for the relation)."""
    how: GroundingHow
    score: float
    detail: str = ""
    """E.g. ``crimson -> red``, ``cube is a synonym of Block``."""


class GoalAlternative(msgspec.Struct, frozen=True):
    """A reading considered and not chosen (or chosen: the first alternative is the winner)."""

    template: str
    score: float
    facts: tuple[str, ...] = ()
    """The goal facts of this reading, as text, when it could be built."""
    rejected_because: str = ""


class Correction(msgspec.Struct, frozen=True):
    """A word of the request read as a known word: ``typed`` ``rde``, ``read`` ``red``."""

    typed: str
    read: str


# requests --------------------------------------------------------------------------------------
class Parse(Message, tag="parse"):
    """Turn a request in English into a goal over the entities the HCG knows now."""

    utterance: Annotated[str, msgspec.Meta(min_length=1, max_length=1000)]


class Choice(msgspec.Struct, frozen=True):
    """The user's answer to one clarifying question: ``words`` as the question named them, the
    ``entity`` chosen among its candidates."""

    words: Annotated[str, msgspec.Meta(min_length=1, max_length=200)]
    entity: Annotated[str, msgspec.Meta(min_length=1, max_length=200)]


class Answer(Message, tag="answer"):
    """Continue ``utterance`` with the answers to its clarifying questions, in the order asked.

    Each choice must answer the question the request (with the choices before it) raises; otherwise
    the reply is ``BadRequest`` naming the question and its candidates."""

    utterance: Annotated[str, msgspec.Meta(min_length=1, max_length=1000)]
    choices: Annotated[tuple[Choice, ...], msgspec.Meta(min_length=1, max_length=16)]


class Explain(Message, tag="explain"):
    """Render a plan in English: one sentence per causal link, or the given answer of one of sophia's
    ``explain_*`` endpoints (about that plan, or about a goal)."""

    plan: Plan | None = None
    """The plan the answer is about (none for answers about a goal: why no plan, what if)."""
    answer: Explanation | None = None


# replies ---------------------------------------------------------------------------------------
class ParsedGoal(Message, tag="parsed_goal"):
    """The goal the utterance asks for, with how sure hermes is and why."""

    goal: Goal
    text: str
    """The goal facts as text, e.g. ``in(red_block, target_bin)``."""
    confidence: float
    needs_confirmation: bool
    """True when confidence is below the threshold: ask the user before acting."""
    templates: tuple[str, ...] = ()
    """The goal template behind each fact of ``goal.facts`` (same order)."""
    evidence: tuple[GroundingEvidence, ...] = ()
    alternatives: tuple[GoalAlternative, ...] = ()
    notes: tuple[str, ...] = ()
    """E.g. a goal fact that holds already, or that no action of the domain makes true."""
    corrections: tuple[Correction, ...] = ()
    """Typos read as known words."""


class Clarification(Message, tag="clarification"):
    """The request is ambiguous: which of ``candidates`` (entity names) was meant, or where to."""

    question: str
    words: str
    """The words that were ambiguous (``the block``) or the missing part (``where``)."""
    candidates: tuple[str, ...]
    evidence: tuple[GroundingEvidence, ...] = ()
    corrections: tuple[Correction, ...] = ()


class MissingReference(msgspec.Struct, frozen=True):
    """Words that refer to nothing in the world now."""

    words: str
    reason: str
    """E.g. ``no block is purple``, ``no entity is a Cup``."""
    closest: tuple[str, ...] = ()
    """Entities that match part of the description (the blocks, when no block is purple)."""


class NotFoundInWorld(Message, tag="not_found_in_world"):
    """The request is about something the HCG does not hold."""

    message: str
    missing: tuple[MissingReference, ...]
    evidence: tuple[GroundingEvidence, ...] = ()
    corrections: tuple[Correction, ...] = ()


class Declined(Message, tag="declined"):
    """Not a request for a goal this robot can pursue.

    ``off_topic``: nothing in it is about the workspace ("tell me a joke"); ``question``: a question,
    not a request; ``unsupported``: a goal the domain cannot express (no such predicate for those
    types); ``conflict``: goals that cannot hold together.
    """

    reason: Literal["off_topic", "question", "unsupported", "conflict"]
    message: str


class ExplanationText(Message, tag="explanation_text"):
    """English sentences, in order (one per causal link for a whole plan or a justification)."""

    sentences: tuple[str, ...]


ParseReply = ParsedGoal | Clarification | NotFoundInWorld | Declined

HEALTH = health_endpoint(SERVICE)
PARSE = Endpoint(SERVICE, "parse", Parse, ParsedGoal | Clarification | NotFoundInWorld | Declined)
ANSWER = Endpoint(SERVICE, "answer", Answer, ParsedGoal | Clarification | NotFoundInWorld | Declined)
EXPLAIN = Endpoint(SERVICE, "explain", Explain, ExplanationText)

Request = Parse | Answer | Explain

ENDPOINTS = (HEALTH, PARSE, ANSWER, EXPLAIN)
TOPICS = ()
