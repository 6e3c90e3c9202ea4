"""From an English request to a goal over grounded HCG entities, or a reason there is none.

The pipeline, per request:

1. normalise and tokenise; decline what is empty, a question, or about nothing in the workspace;
   read inflected verbs as their base (``putting``) and correct typos against the known words
   (`logos_hermes.spelling`, shown in the reply's ``corrections``);
2. split into clauses at ``and`` / ``then`` / commas (a clause without a destination is merged into the
   next one: ``put the red block and the blue block in the bin``; a clause with only an object reuses
   the previous relation: ``… and the blue one too``);
3. chunk each clause into noun phrases (mentions) and cue words, noting the preposition before each;
4. ground each mention against the live entities: its name words, its type words (Concept names and
   synonyms, the domain's type words), its colour words (with synonyms), position words (left/right), a
   pronoun's antecedent, or, for words nothing else explains, hcg-store's semantic search;
5. read the clause with every goal template: fill roles by position and type, use defaults (the only
   gripper, the only bin when the cue says "trash"), rank by cue words, prepositions and embedding
   similarity to the templates' descriptions;
6. the best reading gives the clause's facts, or a clarification (which entity? where?), a
   not-found reply (naming what is missing), or a decline (unsupported by the domain). A clause with
   ``not`` / ``never`` (or ``keep … out of``) gives facts that must not hold.

It never guesses: several entities fit a singular mention -> clarification; a noun that names nothing
in the world -> not found; low confidence -> ``needs_confirmation``. ``chosen`` (the user's answers to
earlier clarifying questions, by the words asked about) settles what was asked.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import msgspec
import numpy as np

from logos_shared.domain import Goal
from logos_shared.domains import GoalWords as GoalTemplate
from logos_shared.domains import RoleWords as Role
from logos_shared.errors import BadRequest
from logos_shared.facts import Fact
from logos_shared.messages.hermes import (
    Choice,
    Clarification,
    Correction,
    Declined,
    GoalAlternative,
    GroundingEvidence,
    MissingReference,
    NotFoundInWorld,
    ParsedGoal,
)

from logos_hermes import lexicon
from logos_hermes.model import LanguageModel, Searcher
from logos_hermes.spelling import Speller
from logos_hermes.world import EntityInfo, World

ParseResult = ParsedGoal | Clarification | NotFoundInWorld | Declined

CONFIRM_BELOW = 0.6
"""Goals with a lower confidence come back with ``needs_confirmation``."""
EMBED_ACCEPT = 0.45
"""Least cosine similarity for words to ground to a node by embedding alone."""
EMBED_MARGIN = 0.08
"""Least lead of the best node over the next for an embedding-only grounding."""

PLACEMENT_PREPS = frozenset({"in", "into", "inside", "within", "on", "onto", "upon", "atop", "to", "towards",
                             "toward", "over", "above", "at"})
NO_CHOICES: Mapping[str, str] = MappingProxyType({})
"""No answers to clarifying questions yet."""
ORDINALS = ("first", "second", "third", "fourth")
"""How the questions for a counted phrase (``both blocks``) name the entity asked for."""
UNCUED_ACCEPT = 0.8
"""Least confidence for a reading whose relation the clause's verb does not name, when the verb's own
relation does not fit the entities (below it the request is declined with that misfit)."""
NEAR_TIE_M = 0.01
"""Two entities within this many metres of the same distance are equally near."""
_POLITE = frozenset({"can", "could", "would", "will", "please", "kindly"})


# ------------------------------------------------------------------------------------------------
# mentions
# ------------------------------------------------------------------------------------------------
@dataclass
class Mention:
    """A noun phrase: its words and what each could refer to."""

    tokens: list[str] = field(default_factory=list)
    prep: str | None = None
    colours: list[tuple[str, str, bool]] = field(default_factory=list)
    types: list[tuple[str, list]] = field(default_factory=list)
    names: list[tuple[str, list[str]]] = field(default_factory=list)
    positions: list[tuple[str, str]] = field(default_factory=list)
    unknown: list[str] = field(default_factory=list)
    pronoun: str | None = None
    one: bool = False
    quant: bool = False
    count: int | None = None
    """How many entities the phrase says it stands for (``both``: two)."""
    plural: bool = False
    after_cue: bool = False
    """A verb of the clause comes before the phrase (so it is not the agent addressed: ``robot, …``)."""
    excluded: list[Mention] = field(default_factory=list)
    """``every block but the green one``: the phrases left out."""
    near: tuple[str, Mention] | None = None
    """``the block nearest the bin``: ``nearest`` or ``furthest``, and the phrase it is measured from."""

    @property
    def text(self) -> str:
        return " ".join(self.tokens)

    @property
    def content(self) -> bool:
        """Words about the world (a colour, a type, a name, a position)."""
        return bool(self.colours or self.types or self.names or self.positions)

    @property
    def many(self) -> bool:
        """The phrase may stand for several entities (``all``, plurals, ``the red and blue blocks``)."""
        return self.quant or self.plural or len(self.colours) > 1


@dataclass
class Grounded:
    mention: Mention
    entities: list[EntityInfo]
    evidence: list[GroundingEvidence]
    score: float
    missing: MissingReference | None = None
    unresolved_pronoun: bool = False
    ask: Clarification | None = None
    """Which of the entities the words fit are meant (``both blocks`` with three blocks)."""
    antecedents: list[list[EntityInfo]] = field(default_factory=list)
    """For a pronoun: what it may refer to, nearest first; each template takes the first that fits it."""


@dataclass
class Clause:
    tokens: list[str]
    mentions: list[Mention]
    cues: list[str]
    other: list[str]
    negated: bool = False
    """The clause says what must not hold (``don't put …``, ``keep … out of …``)."""

    @property
    def text(self) -> str:
        return " ".join(t for t in self.tokens if t not in (",", ";", "?"))


@dataclass
class Reading:
    template: GoalTemplate
    rank: float
    confidence: float = 0.0
    facts: list[Fact] = field(default_factory=list)
    evidence: list[GroundingEvidence] = field(default_factory=list)
    problem: str = ""
    """'' (complete), 'ambiguous', 'missing', 'unsupported' or 'mismatch'."""
    reason: str = ""
    candidates: tuple[str, ...] = ()
    words: str = ""
    objects: list[EntityInfo] = field(default_factory=list)
    destination: dict[str, list[EntityInfo]] = field(default_factory=dict)
    stays: bool = False
    """The facts say where things stay (``do not move X``): they hold in a negated clause too."""


def _asked_words(role: Role) -> str:
    """The words a clarifying question about an unfilled role names: ``where`` for a destination."""
    return "where" if role.position == "destination" else role.name


def _refers(m: Mention, group: list[EntityInfo], antecedents: list[list[EntityInfo]]) -> Grounded:
    """A pronoun grounded as one of its antecedents (the others kept for relations it does not fit)."""
    ev = [GroundingEvidence(m.text, e.name, "pronoun", 0.9, "refers to an earlier mention") for e in group]
    return Grounded(m, list(group), ev, 0.9, antecedents=antecedents)


class Outcome(Exception):
    """A clause ends in a reply other than a goal."""

    def __init__(self, reply: ParseResult) -> None:
        super().__init__(type(reply).__name__)
        self.reply = reply


# ------------------------------------------------------------------------------------------------
# the parser
# ------------------------------------------------------------------------------------------------
class Parser:
    """Parses requests against one `World` snapshot; build a new one when the world changes."""

    def __init__(self, world: World, model: LanguageModel, searcher: Searcher | None = None,
                 confirm_below: float = CONFIRM_BELOW) -> None:
        self.world = world
        self.model = model
        self.searcher = searcher
        self.confirm_below = confirm_below
        self.templates = world.words.goals
        self._all_cues = frozenset(itertools.chain.from_iterable(t.cues + t.strong_cues for t in self.templates))
        self._strong_cues = frozenset(itertools.chain.from_iterable(t.strong_cues for t in self.templates))
        self._descriptions: list[tuple[int, str]] = [
            (i, d) for i, t in enumerate(self.templates) for d in t.descriptions]
        self._desc_matrix = model.embed([d for _, d in self._descriptions])
        self._type_cache: dict[str, list] = {}
        self._grammar = lexicon.grammar_words()
        self.speller = Speller(self._world_words(), self._grammar | self._all_cues)

    def _world_words(self) -> set[str]:
        """The HCG's own vocabulary: entity names and their words, Concepts, synonyms, type words, colours."""
        w = self.world
        words = {n for n in w.entities} | {x for e in w.entities.values() for x in e.words}
        words |= {c.name.lower() for c in w.concepts.values()} | {s for c in w.concepts.values() for s in c.synonyms}
        words |= {t for ts in w.words.types.values() for t in ts}
        words |= {c for colour in w.known_colours() for c in colour.split()}
        return words

    def _known(self, t: str) -> bool:
        return (t in self._grammar or t in self._all_cues or t.isdigit() or bool(self._types(t))
                or bool(self.world.name_entities(t)))

    def _canonical(self, toks: list[str]) -> tuple[list[str], tuple[Correction, ...]]:
        """Inflected verbs read as their base (``putting`` -> ``put``); unknown words corrected."""
        out: list[str] = []
        for t in toks:
            if not self._known(t):
                t = next((b for b in lexicon.verb_bases(t) if b in self._all_cues), t)
            out.append(t)
        unknown = [t for t in out if not self._known(t)]
        if not unknown:
            return out, ()
        fixes = {t: f for t in unknown if (f := self.speller.correct(t)) is not None}
        return [fixes.get(t, t) for t in out], tuple(Correction(t, f) for t, f in fixes.items())

    # entry point -------------------------------------------------------------------------------
    def parse(self, utterance: str, chosen: Mapping[str, str] | None = None) -> ParseResult:
        """The goal the utterance asks for, or why there is none; ``chosen``: answers to earlier
        clarifying questions (the question's ``words`` -> the entity chosen)."""
        text = lexicon.normalise(utterance, self.world.words.phrases)
        toks, corrections = self._canonical(lexicon.tokens(text))
        words = [t for t in toks if t not in (",", ";", "?")]
        if not words:
            return Declined(reason="off_topic", message="There is nothing to do: the request is empty.")
        clauses = self._clauses(toks)
        mentions = [m for c in clauses for m in c.mentions]
        cues = [q for c in clauses for q in c.cues]
        about_world = any(m.content for m in mentions)
        if words[0] in lexicon.QUESTION_WORDS and not (cues and words[0] in ("do",)):
            if about_world or cues:
                return Declined(reason="question", message=(
                    "That is a question, not a request: I turn requests into goals (ask sophia to explain a "
                    "plan, or look at the graph for the current state)."))
            return self._off_topic()
        off_topic_words = set(words) & lexicon.OFF_TOPIC_WORDS
        if not cues and not any(m.prep for m in mentions):
            return self._off_topic()  # neither a verb of the domain nor a destination: not a request
        if off_topic_words and not (cues and about_world):
            return self._off_topic()
        try:
            result = self._parse_clauses(clauses, dict(chosen or {}))
        except Outcome as out:
            result = out.reply
        if corrections and not isinstance(result, Declined):
            result = msgspec.structs.replace(result, corrections=corrections)
        return result

    def answer(self, utterance: str, choices: tuple[Choice, ...]) -> ParseResult:
        """Continue ``utterance`` with the user's answers to its clarifying questions, in the order asked;
        `BadRequest` when a choice answers no question the request raises, or is not a candidate."""
        chosen: dict[str, str] = {}
        for choice in choices:
            asked = self.parse(utterance, chosen)
            if not isinstance(asked, Clarification):
                raise BadRequest(f"the request asks nothing more ({type(asked).__name__}), so the choice of "
                                 f"{choice.entity!r} for {choice.words!r} answers no question", field="choices")
            if asked.words != choice.words:
                raise BadRequest(f"the question is about {asked.words!r}, not {choice.words!r}: {asked.question}",
                                 field="choices")
            if choice.entity not in asked.candidates:
                raise BadRequest(f"{choice.entity!r} is not one of the choices for {asked.words!r}: "
                                 f"{', '.join(asked.candidates)}", field="choices")
            chosen[choice.words] = choice.entity
        return self.parse(utterance, chosen)

    def _off_topic(self) -> Declined:
        kinds = sorted({e.type.lower() for e in self.world.entities.values()})
        return Declined(reason="off_topic", message=(
            "I can only help with the workspace: asking me to put things somewhere, pick them up, let go, or "
            f"move the arm (I know about {', '.join(kinds)})."))

    # clauses -----------------------------------------------------------------------------------
    def _clauses(self, toks: list[str]) -> list[Clause]:
        pieces: list[list[str]] = [[]]
        for i, t in enumerate(toks):
            if t in (",", ";") or (t in ("and", "then", "also", "plus", "afterwards") and not self._coordinates(toks, i)):
                if pieces[-1]:
                    pieces.append([])
                continue
            pieces[-1].append(t)
        clauses = [self._chunk(*self._polarity(p)) for p in pieces if p]
        clauses = [c for c in clauses if c.mentions or c.cues]
        merged: list[Clause] = []
        for clause in clauses:
            prev = merged[-1] if merged else None
            if prev is not None and self._needs_destination(prev) and any(m.prep for m in clause.mentions) \
                    and not self._self_sufficient(clause):
                merged[-1] = Clause(prev.tokens + ["and"] + clause.tokens, prev.mentions + clause.mentions,
                                    prev.cues + clause.cues, prev.other + clause.other,
                                    prev.negated or clause.negated)
            else:
                merged.append(clause)
        return merged

    @staticmethod
    def _polarity(toks: list[str]) -> tuple[list[str], bool]:
        """The clause's words without its negation, and whether it was negated: ``do not put X in Y``
        and ``keep X out of Y`` both read as ``put X in Y``, negated."""
        if any(t in lexicon.KEEP_WORDS for t in toks) and "outof" in toks:
            return ["put" if t in lexicon.KEEP_WORDS else "in" if t == "outof" else t for t in toks], True
        if any(t in lexicon.NEGATION_WORDS for t in toks):
            return [t for t in toks if t not in lexicon.NEGATION_WORDS], True
        return toks, False

    def _coordinates(self, toks: list[str], i: int) -> bool:
        """``and`` between two modifiers of one noun phrase: ``the red and (the) blue blocks``."""
        if i == 0 or i + 1 >= len(toks):
            return False
        before = toks[i - 1]
        j = i + 1
        while j < len(toks) and toks[j] in lexicon.DETERMINERS:
            j += 1
        if j >= len(toks):
            return False
        after = toks[j]
        modifier = lambda w: w in lexicon.COLOUR_OF or w in lexicon.POSITION_WORDS  # noqa: E731
        return modifier(before) and modifier(after)

    def _needs_destination(self, clause: Clause) -> bool:
        """An object and a placing verb but no destination: ``put the red block`` (and …)."""
        if not clause.mentions or any(m.prep for m in clause.mentions):
            return False
        return not (set(clause.cues) & self._strong_cues)

    def _self_sufficient(self, clause: Clause) -> bool:
        return bool(set(clause.cues) & self._strong_cues) and not clause.mentions[0].prep

    # chunking ----------------------------------------------------------------------------------
    def _types(self, word: str) -> list:
        senses = self._type_cache.get(word)
        if senses is None:
            senses = self._type_cache[word] = self.world.type_senses(word)
        return senses

    def _noun_context(self, toks: list[str], i: int) -> bool:
        if i == 0:
            return False
        prev = toks[i - 1]
        if prev == "to" and toks[i] in self._all_cues and i + 1 < len(toks) and (
                toks[i + 1] in lexicon.DETERMINERS or toks[i + 1] in lexicon.QUANTIFIERS
                or toks[i + 1] in lexicon.PRONOUNS):
            return False  # "… as to place the red block …": an infinitive, not "to the place"
        return (prev in lexicon.DETERMINERS or prev in lexicon.PREPOSITIONS or prev in lexicon.COLOUR_OF
                or prev in lexicon.QUANTIFIERS or prev in lexicon.POSITION_WORDS)

    def _is_cue(self, toks: list[str], i: int) -> bool:
        t = toks[i]
        if t not in self._all_cues:
            return False
        if self._types(t) or self.world.name_entities(t):
            return not self._noun_context(toks, i)
        return True

    def _starts_np(self, toks: list[str], i: int) -> bool:
        t = toks[i]
        if t in lexicon.DETERMINERS or t in lexicon.QUANTIFIERS or t in lexicon.PRONOUNS or t in lexicon.COLOUR_OF:
            return True
        if t in lexicon.ONE_WORDS or self._types(t) or self.world.name_entities(t):
            return True
        if t in lexicon.POSITION_WORDS and i + 1 < len(toks):
            nxt = toks[i + 1]
            return bool(nxt in lexicon.ONE_WORDS or self._types(nxt) or nxt in lexicon.COLOUR_OF)
        return False

    def _chunk(self, toks: list[str], negated: bool = False) -> Clause:
        mentions: list[Mention] = []
        cues: list[str] = []
        other: list[str] = []
        prep: str | None = None
        i, n = 0, len(toks)
        while i < n:
            t = toks[i]
            if mentions and (t in lexicon.EXCEPT_WORDS or t in lexicon.NEAREST_WORDS) and i + 1 < n:
                j = i + 1
                while j < n and toks[j] in ("to", "from", "the", "of"):
                    j += 1  # "nearest to the bin", "every block except the red one"
                if j < n and self._starts_np(toks, j):
                    other_np, i = self._noun_phrase(toks, j)
                    if other_np is not None:
                        if t in lexicon.EXCEPT_WORDS:
                            mentions[-1].excluded.append(other_np)
                        else:
                            mentions[-1].near = (lexicon.NEAREST_WORDS[t], other_np)
                        mentions[-1].tokens += [t, *other_np.tokens]
                    continue
            if t in lexicon.PREPOSITIONS and not (t == "to" and i + 1 < n and self._is_cue(toks, i + 1)):
                prep = t
                i += 1
                continue
            if self._is_cue(toks, i):
                cues.append(t)
                prep = None
                i += 1
                continue
            if self._starts_np(toks, i):
                mention, i = self._noun_phrase(toks, i)
                if mention is not None and mentions and mention.positions and not (
                        mention.colours or mention.types or mention.names or mention.one or mention.pronoun):
                    mentions[-1].positions += mention.positions  # "the block on the left"
                    mentions[-1].tokens += [prep or "", *mention.tokens]
                elif mention is not None:
                    mention.prep = prep
                    mention.after_cue = bool(cues)
                    mentions.append(mention)
                prep = None
                continue
            if t not in lexicon.FILLER and t not in lexicon.CONJUNCTIONS and t != "?":
                other.append(t)
            i += 1
        return Clause(toks, mentions, cues, other, negated)

    def _noun_phrase(self, toks: list[str], i: int) -> tuple[Mention | None, int]:
        m = Mention()
        j, n = i, len(toks)
        det = ""
        while j < n:
            t = toks[j]
            has = m.content or m.one or m.unknown
            if t in lexicon.DETERMINERS:
                if has:
                    break
                det = t
            elif t in lexicon.QUANTIFIERS:
                m.quant = True
                m.count = lexicon.COUNTED.get(t, m.count)
                if t == "everything":
                    m.one = True
            elif t == "of" and (m.quant or det) and not has:
                pass
            elif t in lexicon.PRONOUNS:
                if has:
                    break
                m.pronoun = t
                m.tokens.append(t)
                j += 1
                break
            elif t in lexicon.COLOUR_OF:
                canon, syn = lexicon.COLOUR_OF[t]
                if j + 1 < n and toks[j + 1] in lexicon.COLOUR_OF and f"{t} {toks[j + 1]}" in lexicon.COLOUR_OF:
                    canon, syn = lexicon.COLOUR_OF[f"{t} {toks[j + 1]}"]
                m.colours.append((t, canon, syn))
            elif t in lexicon.POSITION_WORDS and (has or j + 1 < n):
                m.positions.append((t, lexicon.POSITION_WORDS[t]))
            elif self._types(t) and not (t in self._all_cues and not has and not det and j > 0):
                m.types.append((t, self._types(t)))
                if lexicon.singular(t) != t and not self.world.type_senses(t) == []:
                    m.plural = m.plural or t not in self.world.entities
            elif self.world.name_entities(t):
                if m.types or m.one:
                    allowed = set().union(*(self.world.descendants(s.concept) for _, ss in m.types for s in ss)) \
                        if m.types else None
                    named = [self.world.entities[e] for e in self.world.name_entities(t)]
                    if allowed is not None and not any(e.type in allowed for e in named):
                        break  # "the gripper home": a second phrase starts
                m.names.append((t, self.world.name_entities(t)))
            elif t in lexicon.ONE_WORDS:
                m.one = True
                m.plural = m.plural or t.endswith("s")
            elif t in ("and", "or") and self._coordinates(toks, j):
                pass
            elif (t in lexicon.PREPOSITIONS or t in lexicon.CONJUNCTIONS or t in lexicon.NEAREST_WORDS
                  or t in lexicon.EXCEPT_WORDS or t in ("?", ",", ";")):
                break
            elif t in self._all_cues and self._is_cue(toks, j):
                break
            elif t in lexicon.FILLER:
                if has:
                    break
            else:
                m.unknown.append(t)
            m.tokens.append(t)
            j += 1
        if m.types:
            m.plural = any(lexicon.singular(w) != w for w, _ in m.types[-1:]) or m.plural
        if not (m.content or m.one or m.unknown or m.pronoun):
            if det in ("that", "this", "those", "these"):
                m.pronoun = det
                return m, max(j, i + 1)
            return None, max(j, i + 1)
        return m, max(j, i + 1)

    # grounding ---------------------------------------------------------------------------------
    def _ground(self, m: Mention, antecedents: list[list[EntityInfo]],
                chosen: Mapping[str, str] = NO_CHOICES) -> Grounded:
        world = self.world
        if m.text in chosen and chosen[m.text] in world.entities:
            e = world.entities[chosen[m.text]]
            if m.pronoun or not m.content:
                return Grounded(m, [e], [GroundingEvidence(m.text, e.name, "choice", 1.0, "the user's choice")], 1.0)
        if m.pronoun:
            if antecedents:
                return _refers(m, antecedents[0], antecedents)
            held = [world.entities[f.args[1]] for f in world.facts
                    if f.predicate == "holding" and len(f.args) == 2 and f.args[1] in world.entities]
            if len(held) == 1:
                ev = [GroundingEvidence(m.text, held[0].name, "pronoun", 0.8, "the entity the gripper holds")]
                return Grounded(m, held, ev, 0.8)
            return Grounded(m, [], [], 0.0, unresolved_pronoun=True)
        cands = list(world.entities.values())
        evidence: list[GroundingEvidence] = []
        score = 1.0
        kind_word = "thing"

        def missing(reason: str, closest: list[EntityInfo]) -> Grounded:
            return Grounded(m, [], evidence, 0.0,
                            MissingReference(m.text, reason, tuple(sorted(e.name for e in closest))))

        for word, names in m.names:
            cands = [e for e in cands if e.name in names]
            s = 1.0 if word in world.entities else 0.9
            evidence += [GroundingEvidence(word, e.name, "name", s, f"{word} is in the name {e.name}") for e in cands]
            score = min(score, s)
            if not cands:
                return missing(f"nothing named {word} fits the other words", [])
        for word, senses in m.types:
            allowed: set[str] = set()
            for sense in senses:
                allowed |= world.descendants(sense.concept)
            before = cands
            cands = [e for e in cands if e.type in allowed]
            sense = next((s for s in senses if any(e.is_a(s.concept) for e in cands)), senses[0])
            kind_word = lexicon.singular(word)
            evidence.append(GroundingEvidence(word, sense.concept, sense.how, sense.score, sense.detail))
            score = min(score, sense.score)
            if not cands:
                names = " or ".join(sorted({s.concept for s in senses}))
                there = [e for e in before]
                return missing(f"no entity is a {names}" if len(before) == len(world.entities)
                               else f"none of them is a {names}", there if len(there) < len(world.entities) else [])
        if m.colours:
            chosen_colour: list[EntityInfo] = []
            for word, canon, syn in m.colours:
                match = [e for e in cands if e.colour == canon]
                s = 0.9 if syn else 1.0
                if not match:
                    match = [e for e in cands if e.colour.split()[-1:] == [canon]]
                    s = 0.7
                if not match:
                    closest = cands if len(cands) < len(world.entities) else []
                    have = sorted({e.colour for e in closest if e.colour})
                    tail = f" (the {kind_word}s are {', '.join(have)})" if have and kind_word != "thing" else ""
                    return missing(f"no {kind_word} is {canon}{tail}", closest)
                detail = f"{word} -> {canon}" if syn else f"colour {canon}"
                evidence += [GroundingEvidence(word, e.name, "colour", s, detail) for e in match]
                score = min(score, s)
                chosen_colour += [e for e in match if e not in chosen_colour]
            cands = chosen_colour
        if m.unknown and not m.types and not m.names and m.content:
            found = self._unknown_noun(m, cands, evidence)
            if found.missing is not None:
                return found
            cands = found.entities
        for x in m.excluded:
            left_out = self._ground(x, antecedents, chosen)
            if left_out.missing is not None:
                return left_out
            cands = [e for e in cands if e not in left_out.entities]
            evidence += [GroundingEvidence(x.text, e.name, "position" if x.positions else "colour", 1.0,
                                           "left out") for e in left_out.entities]
        if m.near is not None and len(cands) > 1:
            picked = self._nearest(m, cands, antecedents, chosen, evidence)
            if picked.missing is not None:
                return picked
            cands, score = picked.entities, min(score, picked.score)
        if m.positions and len(cands) > 1 and all(e.x is not None for e in cands):
            for word, where in m.positions:
                ordered = sorted(cands, key=lambda e: e.x)
                pick = {"left": ordered[0], "right": ordered[-1], "middle": ordered[len(ordered) // 2]}[where]
                evidence.append(GroundingEvidence(word, pick.name, "position", 0.85,
                                                  f"the {where}most seen from the camera"))
                cands = [pick]
                score = min(score, 0.85)
        if not m.content and m.unknown and not m.one:
            return self._ground_by_embedding(m)
        if m.one and not m.content:
            score = min(score, 0.85)
        if m.count is not None and len(cands) > m.count:
            return self._counted(m, cands, evidence, score, chosen)
        pick = chosen.get(m.text)
        if pick is not None and any(e.name == pick for e in cands):
            cands = [world.entities[pick]]
            evidence.append(GroundingEvidence(m.text, pick, "choice", 1.0, "the user's choice"))
        return Grounded(m, cands, evidence, score)

    def _counted(self, m: Mention, cands: list[EntityInfo], evidence: list[GroundingEvidence], score: float,
                 chosen: Mapping[str, str]) -> Grounded:
        """``both blocks`` among three: the ones chosen, asked one at a time (``both blocks``, then
        ``both blocks, the second``, …) until there are as many as the words say."""
        picked: list[EntityInfo] = []
        for k in range(m.count or 0):
            words = m.text if k == 0 else f"{m.text}, the {ORDINALS[k]}"
            left = [e for e in cands if e not in picked]
            pick = self.world.entities.get(chosen.get(words, ""))
            if pick is None or pick not in left:
                names = tuple(e.name for e in left)
                which = f"Which ones do you mean by '{m.text}'? The first:" if k == 0 else f"And the {ORDINALS[k]}:"
                return Grounded(m, [], evidence, 0.0, ask=Clarification(
                    question=f"{which} {self._choices(names)}", words=words, candidates=names))
            picked.append(pick)
            evidence.append(GroundingEvidence(words, pick.name, "choice", 1.0, "the user's choice"))
        return Grounded(m, picked, evidence, score)

    def _unknown_noun(self, m: Mention, cands: list[EntityInfo], evidence: list[GroundingEvidence]) -> Grounded:
        """``the red ball``: a noun no entity's name or type has. Its meaning may name a Concept
        (``mug`` -> Cup); else it is not found, with the entities the other words fit as the nearest."""
        words = " ".join(m.unknown)
        hits = self.searcher.search(words, 3, ("Concept",)) if self.searcher is not None else []
        if hits and hits[0].score >= EMBED_ACCEPT and (len(hits) < 2 or hits[0].score - hits[1].score >= EMBED_MARGIN):
            concept = hits[0].name
            kinds = self.world.descendants(concept)
            fitting = [e for e in cands if e.type in kinds]
            evidence.append(GroundingEvidence(words, concept, "embedding", round(hits[0].score, 3),
                                              f"nearest Concept by meaning ({hits[0].score:.2f})"))
            if fitting:
                return Grounded(m, fitting, evidence, hits[0].score)
            reason = f"no {' '.join(w for w, _, _ in m.colours)} {words} is in the world (no such {concept})"
        else:
            reason = f"nothing in the world is a {words}"
        near = ", ".join(e.phrase for e in cands[:4])
        return Grounded(m, [], evidence, 0.0, MissingReference(
            m.text, reason + (f"; the nearest: {near}" if near else ""), tuple(sorted(e.name for e in cands))))

    def _nearest(self, m: Mention, cands: list[EntityInfo], antecedents: list[list[EntityInfo]],
                 chosen: Mapping[str, str], evidence: list[GroundingEvidence]) -> Grounded:
        """``the block nearest the bin``: the candidate at the least (``furthest``: greatest) distance
        along the table from the entity named after it; ``left of`` / ``right of``: the nearest on that side."""
        which, other = m.near
        ref = self._ground(other, antecedents, chosen)
        if ref.missing is not None:
            return ref
        refs = [e for e in ref.entities if e.x is not None]
        placed = [e for e in cands if e.x is not None and e not in ref.entities]
        if len(refs) != 1 or not placed:
            return Grounded(m, cands, [], 0.5)
        ref_x = refs[0].x
        if which in ("left", "right"):  # seen from the camera, as the position words are
            placed = [e for e in placed if (e.x < ref_x - NEAR_TIE_M if which == "left" else e.x > ref_x + NEAR_TIE_M)]
            if not placed:
                return Grounded(m, [], evidence, 0.0, MissingReference(
                    m.text, f"nothing fits that is {which} of {refs[0].phrase}", tuple(sorted(e.name for e in cands))))
        distance = {e.name: abs(e.x - ref_x) for e in placed}
        ordered = sorted(placed, key=lambda e: -distance[e.name] if which == "furthest" else distance[e.name])
        # two candidates at the same distance stay two: the mention is then ambiguous, and asked about
        best = [e for e in ordered if abs(distance[e.name] - distance[ordered[0].name]) <= NEAR_TIE_M]
        for e in best:
            evidence.append(GroundingEvidence(f"{which} {other.text}", e.name, "position", 0.9,
                                              f"{distance[e.name]:.2f} m from {refs[0].phrase}"))
        return Grounded(m, best, [], 0.9)

    def _ground_by_embedding(self, m: Mention) -> Grounded:
        words = " ".join(m.unknown)
        hits = self.searcher.search(words, 3, ("Entity", "Concept")) if self.searcher is not None else []
        if hits and hits[0].score >= EMBED_ACCEPT and (len(hits) < 2 or hits[0].score - hits[1].score >= EMBED_MARGIN):
            hit = hits[0]
            ev = [GroundingEvidence(words, hit.name, "embedding", round(hit.score, 3),
                                    f"nearest node by meaning ({hit.score:.2f})")]
            if "Entity" in hit.labels and hit.name in self.world.entities:
                return Grounded(m, [self.world.entities[hit.name]], ev, hit.score)
            if "Concept" in hit.labels:
                ents = self.world.of_type(hit.name)
                if ents:
                    return Grounded(m, ents, ev, hit.score)
                return Grounded(m, [], ev, 0.0, MissingReference(m.text, f"no entity is a {hit.name}"))
        near = f" (nearest: {hits[0].name}, {hits[0].score:.2f})" if hits else ""
        return Grounded(m, [], [], 0.0, MissingReference(m.text, f"nothing in the world is called {words}{near}"))

    # templates ---------------------------------------------------------------------------------
    def _similarities(self, text: str) -> np.ndarray:
        """Best cosine of the clause to each template's descriptions."""
        vec = self.model.embed([text])[0]
        scores = self._desc_matrix @ vec
        best = np.full(len(self.templates), -1.0)
        for (ti, _), s in zip(self._descriptions, scores):
            best[ti] = max(best[ti], float(s))
        return best

    def _read(self, t: GoalTemplate, clause: Clause, grounded: list[Grounded], sim: float,
              implied: list[EntityInfo] = (), answers: Mapping[str, str] = NO_CHOICES) -> Reading:
        cues = set(clause.cues)
        strong = bool(cues & set(t.strong_cues))
        weak = bool(cues & set(t.cues))
        cue_score = 1.0 if strong else 0.6 if weak else 0.0
        fills: dict[str, list[tuple[Grounded, float]]] = {r.name: [] for r in t.roles}
        prep_score = 0.0
        unused: list[Grounded] = []
        dest_roles = [r for r in t.roles if r.position == "destination"]
        obj_roles = [r for r in t.roles if r.position in ("object", "any")]

        def fits(g: Grounded, role: Role) -> bool:
            return any(e.is_a(role.type) for e in g.entities)

        def antecedent(g: Grounded) -> Grounded:
            """A pronoun read as the nearest antecedent that fits a role of this relation."""
            roles = dest_roles if g.mention.prep else t.roles
            for group in g.antecedents:
                if any(e.is_a(r.type) for e in group for r in roles):
                    return g if group is g.antecedents[0] else _refers(g.mention, group, g.antecedents)
            return g

        grounded = [antecedent(g) if g.antecedents else g for g in grounded]

        def place(g: Grounded, roles: list[Role]) -> bool:
            for role in roles:
                if fits(g, role) and (not fills[role.name] or role.name in t.plural_roles):
                    fills[role.name].append((g, 1.0))
                    return True
            return False

        for g in grounded:
            prep = g.mention.prep
            implicit = prep is None and g.entities and all(e.type == "Pose" for e in g.entities)
            if prep is not None and prep in t.prepositions and place(g, dest_roles):
                prep_score = max(prep_score, 1.0)
            elif implicit and place(g, dest_roles):
                prep_score = max(prep_score, 0.8)
            elif prep is not None and prep in PLACEMENT_PREPS and place(g, dest_roles):
                prep_score = max(prep_score, 0.5)
            elif prep is None and place(g, obj_roles):
                pass
            elif prep in lexicon.SOURCE_PREPS:
                pass  # where it comes from: understood, not part of the goal
            elif prep is None and any(fills[r.name] for r in obj_roles if r.position == "object") \
                    and place(g, dest_roles):
                prep_score = max(prep_score, 0.3)
            elif g.entities and all(e.is_a("Gripper") for e in g.entities) and not g.mention.after_cue and any(
                    r.type == "Gripper" for r in t.roles) is False:
                pass  # the agent addressed ("robot, …")
            else:
                unused.append(g)
        if implied and "object" in fills and not fills["object"] and prep_score > 0:
            ev = [GroundingEvidence("(implied)", e.name, "pronoun", 0.85, "the object of the previous request")
                  for e in implied]
            fills["object"].append((Grounded(Mention(tokens=["(implied)"], plural=True), list(implied), ev, 0.85), 1.0))
        rank = 0.5 * cue_score + 0.3 * prep_score + 0.4 * max(sim, 0.0)
        reading = Reading(t, rank)
        if unused:
            g = unused[0]
            what = " or ".join(e.phrase for e in g.entities[:3]) or g.mention.text
            kinds = " or ".join(sorted({e.type for e in g.entities})) or "thing"
            wanted = " or ".join(sorted({r.type for r in t.roles}))
            reading.problem = "mismatch"
            reading.reason = (f"{what} ({kinds}) cannot take part in {self._template_text(t)}, "
                              f"which needs a {wanted}")
            if g.antecedents:
                # a pronoun none of whose antecedents fits: ask what it refers to
                reading.words = g.mention.text
                reading.candidates = tuple(e.name for r in t.roles for e in self.world.of_type(r.type)
                                           if not g.mention.prep or r.position == "destination")
            reading.rank -= 0.5
            return reading
        chosen: dict[str, list[EntityInfo]] = {}
        evidence: list[GroundingEvidence] = []
        ground_score = 1.0
        for role in t.roles:
            entries = fills[role.name]
            answer = self.world.entities.get(answers.get(_asked_words(role), ""))
            if not entries and answer is not None and answer.is_a(role.type):
                chosen[role.name] = [answer]
                evidence.append(GroundingEvidence(_asked_words(role), answer.name, "choice", 1.0, "the user's choice"))
                prep_score = max(prep_score, 1.0)
                continue
            if not entries:
                licensed = not role.default_when_cued or bool(cues & set(role.default_cues or t.strong_cues))
                if role.default and licensed:
                    options = self.world.of_type(role.type)
                    if len(options) > 1 and role.default_names:
                        options = [e for e in options if e.name in role.default_names] or options
                    if len(options) > 1 and answers.get(f"the {role.type.lower()}") in {e.name for e in options}:
                        options = [self.world.entities[answers[f"the {role.type.lower()}"]]]
                    if len(options) == 1:
                        chosen[role.name] = options
                        s = 0.95 if not role.default_when_cued else 0.9
                        evidence.append(GroundingEvidence(
                            "(implied)", options[0].name, "default", s, f"the only {role.type} in the world"))
                        ground_score = min(ground_score, s)
                        continue
                    if options:
                        reading.problem, reading.words = "ambiguous", f"the {role.type.lower()}"
                        reading.candidates = tuple(e.name for e in options)
                        reading.reason = f"which {role.type.lower()}?"
                        return reading
                if role.in_fact:
                    reading.problem, reading.words = "missing", _asked_words(role)
                    reading.reason = f"no {role.name} given"
                    reading.objects = [e for g, _ in fills.get("object", []) for e in g.entities]
                    reading.candidates = tuple(e.name for e in self.world.of_type(role.type))
                    reading.rank -= 0.1
                    kinds = tuple(next(r.type for r in t.roles if r.name == a) for a in t.args)
                    if not self.world.supports(t.predicate, kinds):
                        reading.problem = "unsupported"
                        reading.reason = (f"the domain cannot express {self._template_text(t)} between a "
                                          f"{' and a '.join(kinds)}")
                        reading.rank -= 0.1
                    return reading
                continue
            ents: list[EntityInfo] = []
            for g, _ in entries:
                fitting = [e for e in g.entities if e.is_a(role.type)]
                if len(fitting) > 1 and not g.mention.many and role.in_fact:
                    reading.problem, reading.words = "ambiguous", g.mention.text
                    reading.candidates = tuple(e.name for e in fitting)
                    reading.reason = f"{len(fitting)} entities fit '{g.mention.text}'"
                    reading.rank -= 0.05
                    return reading
                ents += [e for e in fitting if e not in ents]
                evidence += [ev for ev in g.evidence if ev.node in {e.name for e in fitting}
                             or ev.how in ("type", "synonym", "embedding")]
                ground_score = min(ground_score, g.score)
            chosen[role.name] = ents
        facts = []
        for combo in itertools.product(*(chosen[a] for a in t.args)):
            names = tuple(e.name for e in combo)
            if len(set(names)) < len(names):
                continue
            facts.append(Fact(t.predicate, names))
        if not facts:
            reading.problem, reading.reason = "mismatch", "an entity cannot stand in a relation to itself"
            return reading
        for combo in {tuple(self.world.entities[a].type for a in f.args) for f in facts}:
            if not self.world.supports(t.predicate, combo):
                reading.problem = "unsupported"
                reading.reason = (f"the domain cannot express {self._template_text(t)} between a "
                                  f"{' and a '.join(combo)}: no action uses {t.predicate}({', '.join(combo)})")
                reading.facts = facts
                reading.rank -= 0.05
                return reading
        for cue in sorted(cues & set(t.cues + t.strong_cues)):
            evidence.append(GroundingEvidence(cue, f"template:{t.name}", "cue", 1.0 if cue in t.strong_cues else 0.6))
        if strong or (weak and prep_score >= 0.8):
            base = 0.95
        elif prep_score >= 0.8 or (weak and prep_score > 0):
            base = 0.85
        elif weak:
            base = 0.75
        elif prep_score > 0:
            base = 0.65
        else:
            base = min(0.9, sim)
        reading.confidence = base * ground_score
        reading.facts = facts
        reading.evidence = evidence
        reading.objects = chosen.get("object", [])
        reading.destination = {r.name: chosen.get(r.name, []) for r in t.roles if r.position == "destination"}
        return reading

    def _read_clause(self, clause: Clause, antecedents: list[list[EntityInfo]],
                     chosen: Mapping[str, str] = NO_CHOICES) -> tuple[Reading, list[Reading]]:
        grounded: list[Grounded] = []
        for m in clause.mentions:
            local = None
            if m.pronoun and not antecedents and m.text not in chosen:
                local = next((k for k in range(len(grounded) - 1, -1, -1) if grounded[k].entities
                              and grounded[k].mention.prep is None and not grounded[k].mention.pronoun), None)
            if local is None:
                grounded.append(self._ground(m, antecedents, chosen))
                continue
            # "clean up the red block by putting it in the bin": "it" is the red block, said twice
            before = grounded.pop(local)
            ev = [GroundingEvidence(m.text, e.name, "pronoun", 0.9, f"refers to {before.mention.text}")
                  for e in before.entities]
            grounded.append(Grounded(m, before.entities, before.evidence + ev, min(before.score, 0.9)))
        missing = [g.missing for g in grounded if g.missing is not None]
        if missing:
            raise Outcome(self._not_found(missing, [ev for g in grounded for ev in g.evidence]))
        for g in grounded:
            if g.ask is not None:
                raise Outcome(g.ask)
            if g.unresolved_pronoun:
                blocks = tuple(e.name for e in self.world.of_type("Block"))
                raise Outcome(Clarification(
                    question=f"What does '{g.mention.text}' refer to? " + self._choices(blocks),
                    words=g.mention.text, candidates=blocks))
        sims = self._similarities(clause.text)
        implied = antecedents[0] if antecedents and all(m.prep for m in clause.mentions) else []
        readings = [self._read(t, clause, grounded, float(sims[i]), implied, chosen)
                    for i, t in enumerate(self.templates)]
        readings.sort(key=lambda r: r.rank, reverse=True)
        return readings[0], readings

    # assembling the reply ----------------------------------------------------------------------
    def _parse_clauses(self, clauses: list[Clause], chosen: Mapping[str, str] = NO_CHOICES) -> ParseResult:
        facts: list[Fact] = []
        facts_not: list[Fact] = []
        templates: list[str] = []
        evidence: list[GroundingEvidence] = []
        alternatives: list[GoalAlternative] = []
        confidence = 1.0
        antecedents: list[list[EntityInfo]] = []
        """What a pronoun may refer to, nearest clause first: its object, then its destinations."""
        previous: Reading | None = None
        for clause in clauses:
            best, readings = self._read_clause(clause, antecedents, chosen)
            if previous is not None and not clause.cues and all(m.prep is None for m in clause.mentions) \
                    and previous.destination and any(previous.destination.values()):
                best = self._ellipsis(previous, clause, antecedents, chosen) or best
            if not best.problem and best.confidence < UNCUED_ACCEPT and clause.cues \
                    and not set(clause.cues) & set(best.template.cues + best.template.strong_cues):
                # "put the gripper in the bin": the verb's own relation cannot take the entities, and
                # another relation that fits them weakly is not what the verb says
                cued = next((r for r in readings if r.problem == "mismatch"
                             and set(clause.cues) & set(r.template.cues + r.template.strong_cues)), None)
                best = cued or best
            if clause.negated and best.problem == "missing" and best.objects:
                # "do not move the green block": it stays where it is
                best = self._staying(best)
            if best.problem:
                raise Outcome(self._problem(best, readings))
            for f in best.facts:
                if clause.negated and not best.stays:
                    if f not in facts_not:
                        facts_not.append(f)
                elif f not in facts:
                    facts.append(f)
                    templates.append(best.template.name)
            evidence += best.evidence
            confidence = min(confidence, best.confidence * self._margin(best, readings))
            alternatives += [self._alternative(r) for r in readings[:4]]
            if best.objects:
                said = [best.objects] + [d for d in best.destination.values() if d]
                antecedents = said + [a for a in antecedents if a not in said]
            previous = best
        facts, templates, notes = self._consolidate(facts, templates)
        both = [f for f in facts_not if f in facts]
        if both:
            raise Outcome(Declined(reason="conflict", message=(
                "The request asks both for and against " + ", ".join(str(f) for f in both) + "; which one do you want?")))
        notes += [f"not {f} holds already" for f in facts_not if f not in self.world.facts]
        goal = Goal(facts=tuple(facts), facts_not=tuple(facts_not))
        confidence = round(confidence, 3)
        return ParsedGoal(
            goal=goal, text=" and ".join([str(f) for f in facts] + [f"not {f}" for f in facts_not]),
            confidence=confidence,
            needs_confirmation=confidence < self.confirm_below, templates=tuple(templates),
            evidence=tuple(dict.fromkeys(evidence)), alternatives=tuple(alternatives), notes=tuple(notes),
        )

    def _ellipsis(self, previous: Reading, clause: Clause, antecedents: list[list[EntityInfo]],
                  chosen: Mapping[str, str] = NO_CHOICES) -> Reading | None:
        """``… and the blue one too``: the previous relation and destination, for new objects."""
        grounded = [self._ground(m, antecedents, chosen) for m in clause.mentions]
        t = previous.template
        obj_role = next((r for r in t.roles if r.name == "object"), None)
        if obj_role is None:
            return None
        objs: list[EntityInfo] = []
        evidence = []
        score = 1.0
        for g in grounded:
            fitting = [e for e in g.entities if e.is_a(obj_role.type)]
            if not fitting:
                return None
            if len(fitting) > 1 and not g.mention.many:
                return Reading(t, 0, problem="ambiguous", words=g.mention.text,
                               candidates=tuple(e.name for e in fitting), reason="ambiguous")
            objs += fitting
            evidence += g.evidence
            score = min(score, g.score)
        dests = [previous.destination[a] for a in t.args if a in previous.destination]
        facts = []
        for o in objs:
            for combo in itertools.product(*dests):
                args = [o.name] + [e.name for e in combo] if t.args[0] == "object" else None
                if args and len(set(args)) == len(args):
                    facts.append(Fact(t.predicate, tuple(args)))
        if not facts:
            return None
        return Reading(t, previous.rank, confidence=previous.confidence * score * 0.95, facts=facts,
                       evidence=evidence, objects=objs, destination=previous.destination)

    def _staying(self, reading: Reading) -> Reading:
        """``do not move X``: the goal that X stays where it is now (in or on what holds it)."""
        names = {e.name for e in reading.objects}
        where = [f for f in sorted(self.world.facts) if f.predicate in ("in", "on") and f.args[0] in names]
        if not where:
            return reading
        return Reading(reading.template, reading.rank, confidence=0.85, facts=where, evidence=reading.evidence,
                       objects=reading.objects, stays=True)

    def _template_text(self, t: GoalTemplate) -> str:
        return f"{t.predicate}({', '.join('?' + a for a in t.args)}) ({t.summary.format(**{a: a for a in t.args})})"

    def _margin(self, best: Reading, readings: list[Reading]) -> float:
        for r in readings[1:]:
            if r.problem == "" and set(r.facts) != set(best.facts) and best.rank - r.rank < 0.1:
                return 0.75
        return 1.0

    def _alternative(self, r: Reading) -> GoalAlternative:
        return GoalAlternative(template=r.template.name, score=round(r.rank, 3),
                               facts=tuple(str(f) for f in r.facts), rejected_because=r.reason)

    def _consolidate(self, facts: list[Fact], templates: list[str]) -> tuple[list[Fact], list[str], list[str]]:
        notes: list[str] = []
        placed: dict[str, list[Fact]] = {}
        for f in facts:
            if f.predicate in ("in", "on") and f.args:
                placed.setdefault(f.args[0], []).append(f)
        keep = []
        for f, t in zip(facts, templates):
            if f.predicate == "holding" and len(f.args) == 2 and f.args[1] in placed:
                notes.append(f"{f} is a step towards {placed[f.args[1]][0]}, not part of the goal")
                continue
            keep.append((f, t))
        for obj, where in placed.items():
            if len({(w.predicate, w.args[1:]) for w in where}) > 1:
                raise Outcome(Declined(reason="conflict", message=(
                    f"{self._phrase(obj)} cannot be both " + " and ".join(self._fact_phrase(w) for w in where)
                    + "; which one do you want?")))
        holds = [f for f, _ in keep if f.predicate == "holding"]
        if len({f.args[0] for f in holds}) < len(holds):
            raise Outcome(Declined(reason="conflict", message=(
                "The gripper can hold one block at a time: " + ", ".join(str(f) for f in holds))))
        for f, _ in keep:
            if f in self.world.facts:
                notes.append(f"{f} holds already")
            elif not self.world.achievable(f):
                notes.append(f"no action of the domain makes {f} true")
        return [f for f, _ in keep], [t for _, t in keep], notes

    def _phrase(self, name: str) -> str:
        e = self.world.entities.get(name)
        return e.phrase if e else name

    def _fact_phrase(self, f: Fact) -> str:
        if f.predicate == "in":
            return f"in {self._phrase(f.args[1])}"
        if f.predicate == "on":
            return f"on {self._phrase(f.args[1])}"
        return str(f)

    def _choices(self, names: tuple[str, ...]) -> str:
        phrases = [self._phrase(n) for n in names]
        if not phrases:
            return ""
        if len(phrases) == 1:
            return f"Did you mean {phrases[0]}?"
        return f"Did you mean {', '.join(phrases[:-1])} or {phrases[-1]}?"

    def _problem(self, best: Reading, readings: list[Reading]) -> ParseResult:
        t = best.template
        if best.problem == "ambiguous":
            return Clarification(
                question=f"Which one do you mean by '{best.words}'? {self._choices(best.candidates)}",
                words=best.words, candidates=best.candidates, evidence=tuple(best.evidence))
        if best.problem == "missing":
            options: list[str] = []
            objects = {e.name for e in best.objects}
            for r in readings:
                if r.problem == "missing" and r.rank >= best.rank - 0.3:
                    options += [c for c in r.candidates if c not in options and c not in objects]
            what = " and ".join(e.phrase for e in best.objects) or "it"
            if best.words == "object":
                question = "Which object do you mean? " + self._choices(tuple(options))
            else:
                question = t.question.format(objects=what) + " " + self._choices(tuple(options))
            return Clarification(question=question, words=best.words, candidates=tuple(options))
        if best.problem == "mismatch" and best.words:
            return Clarification(question=f"What does '{best.words}' refer to? " + self._choices(best.candidates),
                                 words=best.words, candidates=best.candidates)
        if best.problem == "unsupported":
            return Declined(reason="unsupported", message=f"That goal is not supported: {best.reason}.")
        return Declined(reason="unsupported", message=f"I cannot make a goal of that: {best.reason}.")

    def _not_found(self, missing: list[MissingReference], evidence: list[GroundingEvidence]) -> NotFoundInWorld:
        parts = [f"'{m.words}': {m.reason}" for m in missing]
        return NotFoundInWorld(message="Not in the world: " + "; ".join(parts) + ".", missing=tuple(missing),
                               evidence=tuple(evidence))
