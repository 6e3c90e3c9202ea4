"""The world hermes grounds against, built from HCG records and the domain model."""

from __future__ import annotations

from logos_shared.facts import Fact


def test_entities_have_types_colours_and_ancestry(world):
    red = world.entities["red_block"]
    assert red.type == "Block" and red.colour == "red"
    assert red.is_a("Place") and red.is_a("Object")
    assert red.phrase == "the red block"
    assert world.entities["gripper"].colour == "dark grey"
    assert world.entities["home"].phrase == "the home pose"


def test_type_words_come_from_concepts_and_the_lexicon(world):
    assert world.type_senses("mug")[0].concept == "Cup"
    assert world.type_senses("mug")[0].how == "synonym"
    assert world.type_senses("cube")[0].concept == "Block"
    assert world.type_senses("blocks")[0].concept == "Block"
    assert {s.concept for s in world.type_senses("container")} == {"Container", "Bin"}
    assert world.type_senses("table")[0].how == "type"


def test_the_domain_says_which_relations_it_supports(world):
    assert world.supports("in", ("Block", "Bin"))
    assert world.supports("on", ("Block", "Table"))
    assert world.supports("on", ("Block", "Block"))  # stacking
    assert not world.supports("on", ("Bin", "Block"))
    assert not world.supports("in", ("Camera", "Bin"))
    assert world.achievable(Fact("in", ("red_block", "target_bin")))
    assert world.achievable(Fact("on", ("red_block", "table")))  # holds now
    assert Fact("on", ("red_block", "table")) in world.facts
