"""Typo correction against a known vocabulary."""

from __future__ import annotations

import pytest

from logos_hermes.spelling import Speller

SPELLER = Speller(["red", "blue", "green", "grey", "block", "cube", "bin", "table"], ["the", "tea", "put", "it", "all"])


@pytest.mark.parametrize(("typed", "read"), [
    ("rde", "red"), ("bleu", "blue"), ("gren", "green"), ("blok", "block"), ("teh", "the"), ("pit", "put"),
])
def test_one_edit_away_is_corrected(typed, read):
    assert SPELLER.correct(typed) == read


@pytest.mark.parametrize("word", ["red", "ball", "poem", "xyz", "an", "blocks2"])
def test_known_short_or_far_words_stay(word):
    assert SPELLER.correct(word) is None  # "ball" is not read as "all": a typo never drops a letter


def test_corrections_are_listed_once():
    tokens, made = SPELLER.correct_all(["put", "teh", "rde", "block", "rde"])
    assert tokens == ["put", "the", "red", "block", "red"]
    assert [(c.typed, c.read) for c in made] == [("teh", "the"), ("rde", "red")]
