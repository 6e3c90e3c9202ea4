"""Typos corrected against the words hermes knows: the HCG's entity names, Concepts and their
synonyms, colours, the domain's cue words and the grammar's words.

A word is corrected only when it is unknown and one known word (preferring the world's own
vocabulary, then `_preference`) is one edit away, counting a swap of two neighbouring letters as one edit (optimal string
alignment, rapidfuzz's ``OSA``). A correction never drops a letter from what was typed ("ball" is not
read as "all", "pit" not as "it"), and words of three letters or fewer are corrected only by a
substitution or a swap, so unknown words stay unknown rather than becoming something else.
"""

from __future__ import annotations

from collections.abc import Iterable

from rapidfuzz import fuzz, process
from rapidfuzz.distance import OSA

from logos_shared.messages.hermes import Correction

MIN_LENGTH = 3
"""Shorter words are never corrected."""


class Speller:
    """Corrects unknown words; ``world_words`` win over ``grammar_words`` at the same distance."""

    def __init__(self, world_words: Iterable[str], grammar_words: Iterable[str]) -> None:
        self._world = sorted({w for w in world_words if len(w) >= MIN_LENGTH and w.isalpha()})
        grammar = {w for w in grammar_words if len(w) >= MIN_LENGTH and w.isalpha()}
        self._grammar = sorted(grammar - set(self._world))
        self.known = frozenset(world_words) | frozenset(grammar_words)

    def correct(self, word: str) -> str | None:
        """The known word meant by an unknown ``word``, or None (known, too short, or no single match)."""
        if word in self.known or len(word) < MIN_LENGTH or not word.isalpha():
            return None
        for vocabulary in (self._world, self._grammar):
            hits = [w for w, _, _ in process.extract(word, vocabulary, scorer=OSA.distance, score_cutoff=1,
                                                     limit=8)
                    if len(w) >= len(word) and (len(word) > 3 or len(w) == len(word))]
            if len(hits) == 1:
                return hits[0]
            if len(hits) > 1:
                ranked = sorted(hits, key=lambda w: _preference(word, w))
                return ranked[0] if _preference(word, ranked[0]) != _preference(word, ranked[1]) else None
        return None

    def correct_all(self, tokens: list[str]) -> tuple[list[str], tuple[Correction, ...]]:
        """The tokens with unknown words corrected, and the corrections made."""
        out, made = [], []
        for t in tokens:
            fixed = self.correct(t)
            if fixed is None:
                out.append(t)
            else:
                out.append(fixed)
                made.append(Correction(t, fixed))
        return out, tuple(dict.fromkeys(made))


def _preference(typed: str, known: str) -> tuple[bool, float, bool]:
    """Sort key among known words one edit away: the same letters swapped ("teh": the over tea), then
    most letters in common in order ("gren": green over grey), then the same length."""
    return sorted(typed) != sorted(known), -fuzz.ratio(typed, known), len(known) != len(typed)
