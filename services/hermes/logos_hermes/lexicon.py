"""Hermes's own words: the grammar (articles, quantifiers, pronouns, prepositions, position words,
negation and filler), colours and their synonyms, and the grammar's multi-word expressions.

Everything about a domain (its type words, verbs, expressions, how its predicates read) comes from the
domain's ``words.toml`` through `logos_shared.domains`; the world supplies entity names and Concepts.
All entries are lowercase.
"""

from __future__ import annotations

import functools
import re

from logos_shared.domains import Phrase

COLOURS: dict[str, tuple[str, ...]] = {
    "red": ("crimson", "scarlet", "ruby", "cherry", "vermilion", "vermillion", "carmine", "maroon",
            "burgundy", "reddish"),
    "blue": ("navy", "azure", "cobalt", "sapphire", "cyan", "indigo", "turquoise", "cerulean", "bluish",
             "sky"),
    "green": ("emerald", "lime", "olive", "jade", "mint", "chartreuse", "greenish"),
    "grey": ("gray", "silver", "slate", "ash", "greyish", "grayish"),
    "dark grey": ("charcoal", "gunmetal", "dark gray"),
    "brown": ("tan", "beige", "chocolate", "wooden", "brownish"),
    "purple": ("violet", "lilac", "lavender", "magenta", "mauve", "plum"),
    "yellow": ("gold", "golden", "amber", "lemon", "mustard"),
    "orange": ("tangerine", "apricot"),
    "pink": ("rose", "fuchsia", "salmon"),
    "black": ("ebony", "jet"),
    "white": ("ivory", "cream"),
}
"""Canonical colour -> synonyms. Colours no entity has (purple …) still ground as colours, so a request
about a purple block is answered "there is no purple block" rather than guessed."""

COLOUR_OF: dict[str, tuple[str, bool]] = {}
"""word -> (canonical colour, is a synonym)."""
for _canon, _syns in COLOURS.items():
    COLOUR_OF[_canon] = (_canon, False)
    for _syn in _syns:
        COLOUR_OF.setdefault(_syn, (_canon, True))

DETERMINERS = frozenset({"the", "a", "an", "this", "that", "these", "those", "my", "your", "our", "its", "some",
                         "any", "another", "other"})
QUANTIFIERS = frozenset({"all", "every", "each", "both", "everything"})
COUNTED = {"both": 2}
"""Quantifiers that say how many entities they stand for."""
PRONOUNS = frozenset({"it", "them", "they"})
ONE_WORDS = frozenset({"one", "ones", "thing", "things", "object", "objects", "item", "items"})
POSITION_WORDS: dict[str, str] = {
    "left": "left", "leftmost": "left", "right": "right", "rightmost": "right",
    "middle": "middle", "centre": "middle", "center": "middle", "central": "middle",
}
NEAREST_WORDS: dict[str, str] = {"nearest": "nearest", "closest": "nearest", "furthest": "furthest",
                                  "farthest": "furthest", "leftof": "left", "rightof": "right"}
"""``the block nearest (to) the bin``: the entity whose position is nearest (furthest from) another's;
``the block (to the) left of the blue one``: the nearest on that side of it."""
EXCEPT_WORDS = frozenset({"but", "except", "excluding", "besides", "apart"})
"""``every block but the green one``: the phrase after it is left out of the quantified one before."""
NEGATION_WORDS = frozenset({"not", "never", "nor"})
KEEP_WORDS = frozenset({"keep", "leave", "hold"})
"""``keep the red block out of the bin``: with ``out of`` (or ``away from``), the goal is that it is not there."""
SOURCE_PREPS = frozenset({"from", "off", "outof"})
PREPOSITIONS = frozenset({"in", "into", "inside", "within", "on", "onto", "upon", "atop", "to", "towards", "toward",
                          "over", "above", "at", "from", "off", "outof", "next", "near", "beside", "under", "below",
                          "behind"})
CONJUNCTIONS = frozenset({"and", "then", "also", "plus", "afterwards", "after", ";", ","})
QUESTION_WORDS = frozenset({"what", "where", "who", "why", "how", "when", "which", "whats", "is", "are", "does",
                            "do", "did", "whose"})
FILLER = frozenset({
    "please", "could", "can", "would", "will", "you", "i", "me", "we", "us", "want", "wanna", "like", "need",
    "kindly", "now", "just", "ahead", "be", "is", "are", "am", "should", "must", "to", "of", "for", "so", "ok",
    "okay", "hey", "robot", "now", "right", "away", "too", "as", "well", "there", "here", "up", "down", "back",
    "carefully", "gently", "quickly", "slowly", "immediately", "then", "again", "make", "sure", "let", "lets",
    "let's", "try", "with", "yourself", "thanks", "thank", "if", "mind", "do", "go", "get", "have", "has", "was",
    "were", "been", "being", "over", "there", "and", "or", "but", "not", "no", "yes", "hi", "hello", "pls",
    "plz", "gonna", "going", "time", "moment", "finally", "first", "next", "last", "it", "its",
})
OFF_TOPIC_WORDS = frozenset({
    "joke", "jokes", "weather", "rain", "sunny", "forecast", "song", "sing", "poem", "story", "news", "politics",
    "recipe", "cook", "movie", "film", "music", "football", "score", "stock", "stocks", "price", "meaning",
    "life", "love", "dance", "capital", "president", "email", "translate", "homework", "game", "play",
    "funny", "birthday", "dinner", "lunch", "pizza", "coffee", "tea", "name", "age", "old", "feel", "feeling",
    "today", "tomorrow", "yesterday", "clock", "date",
})
"""Words that mark a request as off-topic when nothing in it is about the workspace."""

PHRASES: tuple[tuple[str, str], ...] = (
    (r"\bon top of\b", "onto"),
    (r"\bon to\b", "onto"),
    (r"\bin to\b", "into"),
    (r"\binside of\b", "into"),
    (r"\bout of\b", "outof"),
    (r"\bnext to\b", "next"),
    (r"\bwhat's\b", "whats"),
    (r"\baway from\b", "outof"),
    (r"\b(?:(?:to|on) the )?left of\b", "leftof"),
    (r"\b(?:(?:to|on) the )?right of\b", "rightof"),
    (r"\bapart from\b", "except"),
    (r"\bother than\b", "except"),
    (r"\bno longer\b", "not"),
    (r"\bwhat is\b", "whats"),
)
"""Multi-word expressions of the grammar, rewritten to one token before tokenising (order matters);
a domain's own expressions come from its words and are applied after these."""

_COMPILED = tuple((re.compile(p), r) for p, r in PHRASES)
_ARROW = re.compile(r"\s*(?:->|=>|\u2192)\s*")
"""The terse form ``red block -> bin``: an arrow reads as ``to``."""
_TOKEN = re.compile(r"[a-z0-9_]+|[,;?]")


@functools.lru_cache(maxsize=8)
def _compiled(phrases: tuple[Phrase, ...]) -> tuple[tuple[re.Pattern[str], str], ...]:
    return tuple((re.compile(p.pattern), p.token) for p in phrases)


def normalise(text: str, phrases: tuple[Phrase, ...] = ()) -> str:
    """Lowercase, unify apostrophes and hyphens, and rewrite the multi-word expressions (the grammar's,
    then the domain's ``phrases``)."""
    text = text.lower().replace("\u2019", "'")
    text = _ARROW.sub(" to ", text).replace("-", " ")
    text = re.sub(r"\s+", " ", text).strip()
    for pattern, repl in _COMPILED + _compiled(phrases):
        text = pattern.sub(repl, text)
    return text


def tokens(text: str) -> list[str]:
    """The tokens of a normalised text: words (``red_block`` stays one) and , ; ? marks."""
    return _TOKEN.findall(text.replace("'s ", " ").replace("n't", " not"))


def verb_bases(word: str) -> tuple[str, ...]:
    """Candidate base forms of an inflected verb: putting -> put, placed -> place, drops -> drop."""
    out: list[str] = []
    for suffix in ("ing", "ed", "es", "s"):
        if len(word) > len(suffix) + 2 and word.endswith(suffix):
            stem = word[: -len(suffix)]
            out += [stem, stem + "e"]
            if len(stem) > 2 and stem[-1] == stem[-2]:
                out.append(stem[:-1])
    return tuple(out)


def grammar_words() -> frozenset[str]:
    """Every word of hermes's own grammar (what a typo may be corrected to besides the world's words)."""
    return (DETERMINERS | QUANTIFIERS | PRONOUNS | ONE_WORDS | frozenset(POSITION_WORDS) | PREPOSITIONS
            | CONJUNCTIONS | QUESTION_WORDS | FILLER | OFF_TOPIC_WORDS | frozenset(COLOUR_OF) | frozenset(NEAREST_WORDS)
            | EXCEPT_WORDS | NEGATION_WORDS | KEEP_WORDS)


def singular(word: str) -> str:
    """A crude singular: blocks -> block, boxes -> box, trays -> tray (enough for type words)."""
    if len(word) > 4 and word.endswith("ies"):
        return word[:-3] + "y"
    if len(word) > 3 and word.endswith(("xes", "ches", "shes", "sses")):
        return word[:-2]
    if len(word) > 3 and word.endswith("s") and not word.endswith("ss"):
        return word[:-1]
    return word
