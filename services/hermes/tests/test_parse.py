"""Parsing requests into goals: grounding, templates, clarification, not-found, decline, conjunction."""

from __future__ import annotations

from pathlib import Path

import pytest

from logos_hermes.evaluation import check, load_requests, score
from logos_shared.errors import BadRequest
from logos_shared.facts import Fact
from logos_shared.messages.hermes import Choice, Clarification, Declined, NotFoundInWorld, ParsedGoal


F = Fact.parse
REQUESTS = Path(__file__).resolve().parents[3] / "tests" / "data" / "requests.toml"


def goal(parser, text: str) -> ParsedGoal:
    result = parser.parse(text)
    assert isinstance(result, ParsedGoal), f"{text!r}: {result}"
    return result


def how(result, words: str) -> dict[str, str]:
    return {ev.node: ev.how for ev in result.evidence if ev.words == words}


@pytest.mark.parametrize("text", [
    "put the red block in the bin",
    "trash the red block",
    "I want the red block gone",
    "drop the red one into the container",
    "place the crimson cube into the bin",
])
def test_paraphrases_give_the_same_goal(parser, text):
    result = goal(parser, text)
    assert result.goal.facts == (F("in(red_block, target_bin)"),)
    assert result.templates == ("put_in_container",)
    assert not result.needs_confirmation and 0.6 <= result.confidence <= 1.0


def test_evidence_says_how_words_grounded(parser):
    result = goal(parser, "place the crimson cube into the bin")
    assert how(result, "crimson") == {"red_block": "colour"}
    assert how(result, "cube") == {"Block": "synonym"}
    assert how(result, "bin") == {"Bin": "type"}
    crimson = next(ev for ev in result.evidence if ev.words == "crimson")
    assert "red" in crimson.detail and 0 < crimson.score < 1
    assert any(ev.how == "cue" and ev.node == "template:put_in_container" for ev in result.evidence)


def test_names_and_defaults_are_evidence(parser):
    result = goal(parser, "move the green cube to the target bin")
    assert how(result, "target") == {"target_bin": "name"}
    trashed = goal(parser, "trash the red block")
    assert any(ev.how == "default" and ev.node == "target_bin" for ev in trashed.evidence)


def test_alternatives_are_reported(parser):
    result = goal(parser, "put the red block in the bin")
    assert result.alternatives[0].template == "put_in_container"
    assert len(result.alternatives) >= 2
    assert any(a.rejected_because for a in result.alternatives[1:])


def test_templates_are_data_for_every_domain_predicate(world):
    from logos_shared.domains import domain_names
    from logos_shared.ontology import default_domain_path, load_domain
    from logos_shared.records import domain_model

    predicates = set()
    for name in domain_names():  # the words are every domain's, merged
        change = load_domain(default_domain_path(name))
        predicates |= {p.name for p in domain_model(change.upsert_nodes, change.upsert_rels, name).predicates}
    assert world.words.goals
    assert {t.predicate for t in world.words.goals} <= predicates
    for t in world.words.goals:
        assert t.descriptions and set(t.args) <= {r.name for r in t.roles}


@pytest.mark.parametrize(("text", "fact"), [
    ("put the green block on the table", "on(green_block, table)"),
    ("pick up the green block", "holding(gripper, green_block)"),
    ("open the gripper", "gripper_empty(gripper)"),
    ("go home", "arm_at(gripper, home)"),
    ("move the gripper over the red block", "arm_at(gripper, red_block)"),
])
def test_each_template(parser, text, fact):
    assert goal(parser, text).goal.facts == (F(fact),)


def test_a_goal_that_holds_already_is_noted(parser):
    result = goal(parser, "put the green block on the table")
    assert any("holds already" in n for n in result.notes)


def test_ambiguity_asks_which(parser):
    result = parser.parse("put the block in the bin")
    assert isinstance(result, Clarification)
    assert set(result.candidates) == {"red_block", "blue_block", "green_block"}
    assert "red block" in result.question and result.words == "the block"


def test_a_missing_destination_asks_where(parser):
    result = parser.parse("move the red block")
    assert isinstance(result, Clarification)
    assert result.question.startswith("Where should I put the red block?")
    # the bin, the table, or on top of another block (the domain stacks blocks)
    assert set(result.candidates) == {"target_bin", "table", "blue_block", "green_block"}


@pytest.mark.parametrize(("text", "words"), [
    ("put the purple block in the bin", "the purple block"),
    ("put the red block in the mug", "the mug"),
    ("put the widget in the bin", "the widget"),
])
def test_what_does_not_exist_is_named(parser, text, words):
    result = parser.parse(text)
    assert isinstance(result, NotFoundInWorld)
    assert [m.words for m in result.missing] == [words]
    assert words in result.message


def test_not_found_says_what_there_is(parser):
    result = parser.parse("put the purple block in the bin")
    assert "no block is purple" in result.missing[0].reason
    assert set(result.missing[0].closest) == {"red_block", "blue_block", "green_block"}
    mug = parser.parse("put the red block in the mug")
    assert "Cup" in mug.missing[0].reason


@pytest.mark.parametrize(("text", "reason"), [
    ("tell me a joke", "off_topic"),
    ("what's the weather", "off_topic"),
    ("where is the red block?", "question"),
    ("put the camera on the blue block", "unsupported"),
    ("put the red block in the bin and on the table", "conflict"),
])
def test_declined_with_a_reason(parser, text, reason):
    result = parser.parse(text)
    assert isinstance(result, Declined) and result.reason == reason, result


def test_stacking_is_a_goal_of_this_domain(parser):
    result = goal(parser, "stack the blue block on top of the green block")
    assert result.goal.facts == (F("on(blue_block, green_block)"),)
    assert result.templates == ("stack_on_block",)


def test_several_goals_make_a_conjunction(parser):
    result = goal(parser, "put the red block in the bin and the blue one on the table")
    assert set(result.goal.facts) == {F("in(red_block, target_bin)"), F("on(blue_block, table)")}
    assert result.templates == ("put_in_container", "put_on_surface")
    both = goal(parser, "put the red and blue blocks in the bin")
    assert set(both.goal.facts) == {F("in(red_block, target_bin)"), F("in(blue_block, target_bin)")}


def test_a_pronoun_refers_to_the_previous_object(parser):
    result = goal(parser, "pick up the red block and put it in the bin")
    assert result.goal.facts == (F("in(red_block, target_bin)"),)
    assert any("step towards" in n for n in result.notes)


def test_a_pronoun_refers_to_the_nearest_antecedent_that_fits_the_verb(drawer_parser):
    result = goal(drawer_parser, "put the red block in the drawer and close it")
    assert set(result.goal.facts) == {F("in_drawer(red_block, drawer)"), F("closed(drawer)")}
    # "in it" takes a destination: the drawer again, though the red block was said first
    result = goal(drawer_parser, "put the red block in the drawer and put the blue block in it")
    assert set(result.goal.facts) == {F("in_drawer(red_block, drawer)"), F("in_drawer(blue_block, drawer)")}
    # the block is still the nearest antecedent for what takes a block
    result = goal(drawer_parser, "put the red block in the drawer and lift it")
    assert F("holding(gripper, red_block)") in result.goal.facts


def test_a_pronoun_nothing_said_fits_is_asked_about(drawer_parser):
    result = drawer_parser.parse("close the drawer and pick it up")
    assert isinstance(result, Clarification) and result.words == "it"
    assert set(result.candidates) == {"red_block", "blue_block"}
    # the block and the table were said, but closing takes a drawer: asked, not read as either
    result = drawer_parser.parse("put the red block on the table and close it")
    assert isinstance(result, Clarification) and result.words == "it" and result.candidates == ("drawer",)


def test_both_among_three_asks_which_two(parser, drawer_parser):
    asked = parser.parse("put both blocks in the bin")
    assert isinstance(asked, Clarification) and asked.words == "both blocks"
    assert set(asked.candidates) == {"red_block", "blue_block", "green_block"}
    second = parser.parse("put both blocks in the bin", {"both blocks": "red_block"})
    assert isinstance(second, Clarification) and set(second.candidates) == {"blue_block", "green_block"}
    result = parser.answer("put both blocks in the bin", (Choice("both blocks", "red_block"),
                                                            Choice(second.words, "green_block")))
    assert isinstance(result, ParsedGoal)
    assert set(result.goal.facts) == {F("in(red_block, target_bin)"), F("in(green_block, target_bin)")}
    with pytest.raises(BadRequest, match="not one of the choices"):
        parser.answer("put both blocks in the bin", (Choice("both blocks", "red_block"),
                                                     Choice(second.words, "red_block")))
    # two blocks in the world: both are meant, nothing to ask
    result = goal(drawer_parser, "put both blocks in the drawer")
    assert set(result.goal.facts) == {F("in_drawer(red_block, drawer)"), F("in_drawer(blue_block, drawer)")}


def test_low_confidence_needs_confirmation(world, model, records):
    from logos_hermes.parser import Parser

    strict = Parser(world, model, None, confirm_below=0.99)
    result = strict.parse("drop the red one into the container")
    assert isinstance(result, ParsedGoal) and result.needs_confirmation
    assert result.confidence < 0.99


def test_the_request_set(parser, drawer_parser):
    failures = []
    entries = load_requests(REQUESTS, "tuning")
    assert len(entries) >= 90
    drawer = load_requests(REQUESTS, "tuning", domain="drawer")
    assert drawer
    for entry, on in [(e, parser) for e in entries] + [(e, drawer_parser) for e in drawer]:
        problem = check(entry, on.parse(entry["text"]))
        if problem:
            failures.append(f"{entry['text']!r}: {problem}")
    assert not failures, "\n".join(failures)


def test_the_held_back_requests_score_apart(parser):
    held_back = load_requests(REQUESTS, "held_back")
    assert len(held_back) >= 25 and not {e["text"] for e in held_back} & {e["text"] for e in load_requests(REQUESTS, "tuning")}
    right, failures = score(held_back, parser.parse)
    print(f"held back: {right}/{len(held_back)}; " + "; ".join(f"{t!r}: {p}" for t, p in failures.items()))
    assert right / len(held_back) >= 0.8, failures


def test_a_typo_is_corrected_and_shown(parser):
    result = goal(parser, "put the rde block in the bin")
    assert result.goal.facts == (F("in(red_block, target_bin)"),)
    assert [(c.typed, c.read) for c in result.corrections] == [("rde", "red")]
    assert not parser.parse("put the red block in the bin").corrections


def test_a_word_that_is_nothing_is_not_guessed(parser):
    result = parser.parse("put the red ball in the bin")
    assert isinstance(result, NotFoundInWorld)
    assert result.missing[0].words == "the red ball" and result.missing[0].closest == ("red_block",)
    assert "ball" in result.missing[0].reason and "the red block" in result.missing[0].reason


def test_off_topic_with_a_world_word_is_declined(parser):
    result = parser.parse("write me a poem about robots")
    assert isinstance(result, Declined) and result.reason == "off_topic"


def test_negation_gives_facts_that_must_not_hold(parser):
    result = goal(parser, "keep the red block out of the bin")
    assert result.goal.facts == () and result.goal.facts_not == (F("in(red_block, target_bin)"),)
    assert result.text == "not in(red_block, target_bin)"
    conflict = parser.parse("put the red block in the bin and don't put the red block in the bin")
    assert isinstance(conflict, Declined) and conflict.reason == "conflict"


def test_except_leaves_out_and_nearest_measures(parser):
    but = goal(parser, "put every block but the green one in the bin")
    assert set(but.goal.facts) == {F("in(red_block, target_bin)"), F("in(blue_block, target_bin)")}
    near = goal(parser, "pick up the block nearest the bin")
    far = goal(parser, "pick up the block furthest from the bin")
    assert near.goal.facts == (F("holding(gripper, green_block)"),)
    assert far.goal.facts == (F("holding(gripper, red_block)"),)


def test_a_pronoun_refers_back_within_one_clause(parser):
    result = goal(parser, "clean up the red block by putting it in the bin")
    assert result.goal.facts == (F("in(red_block, target_bin)"),)
    assert any(ev.how == "pronoun" and ev.node == "red_block" for ev in result.evidence)


@pytest.mark.parametrize(("text", "choices", "fact"), [
    ("put the block in the bin", [("the block", "blue_block")], "in(blue_block, target_bin)"),
    ("move the red block", [("where", "table")], "on(red_block, table)"),
    ("move the red block", [("where", "green_block")], "on(red_block, green_block)"),
    ("drop it in the bin", [("it", "green_block")], "in(green_block, target_bin)"),
    ("move the block", [("the block", "red_block"), ("where", "target_bin")], "in(red_block, target_bin)"),
])
def test_an_answer_continues_the_request(parser, text, choices, fact):
    asked = parser.parse(text)
    assert isinstance(asked, Clarification) and asked.words == choices[0][0]
    result = parser.answer(text, tuple(Choice(w, e) for w, e in choices))
    assert isinstance(result, ParsedGoal) and result.goal.facts == (F(fact),)
    assert any(ev.how == "choice" for ev in result.evidence)


@pytest.mark.parametrize(("text", "choices", "says"), [
    ("put the block in the bin", [("the block", "target_bin")], "not one of the choices"),
    ("put the block in the bin", [("where", "table")], "the question is about 'the block'"),
    ("put the red block in the bin", [("the block", "red_block")], "asks nothing more"),
])
def test_an_answer_that_answers_nothing_is_refused(parser, text, choices, says):
    with pytest.raises(BadRequest, match=says):
        parser.answer(text, tuple(Choice(w, e) for w, e in choices))

