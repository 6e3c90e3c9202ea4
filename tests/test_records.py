"""The HCG's record layout: every value type converts record -> value -> record and value -> record ->
value without loss, and a malformed record gives a typed error naming the property."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared import records
from logos_shared.domain import DomainModel, Entity, Goal, Parameter, Schema, TypeDef
from logos_shared.errors import BadRequest
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.plans import Ordering, Plan, PlanStep
from logos_shared.world import Slipped
from logos_shared.records import (
    ConceptView,
    EntityView,
    InvalidRecord,
    PlanHeader,
    StoredPlan,
    StoredStep,
    Taxonomy,
)
from logos_shared.records.schemas import _Index, scoped_uuid

UUID = "3f0c1b8e-6a55-4c2e-9d7a-1b2c3d4e5f60"


@pytest.fixture(scope="module")
def domain():
    change = load_domain(default_domain_path())
    return change.upsert_nodes, change.upsert_rels


def labelled(nodes, label):
    return [n for n in nodes if label in n.labels]


def with_props(node: NodeRecord, **changes) -> NodeRecord:
    props = {k: v for k, v in {**node.properties, **changes}.items() if v is not None}
    return msgspec.structs.replace(node, properties=props)


def raises_naming(prop: str, record: str | None = None):
    """Asserts the block raises `InvalidRecord` (a `BadRequest`) naming ``prop`` (and ``record``)."""

    class Check:
        def __enter__(self):
            self.ctx = pytest.raises(InvalidRecord)
            self.info = self.ctx.__enter__()
            return self.info

        def __exit__(self, *exc):
            handled = self.ctx.__exit__(*exc)
            err = self.info.value
            assert isinstance(err, BadRequest)
            assert err.property == prop and prop in str(err), str(err)
            assert err.detail["property"] == prop
            if record is not None:
                assert err.record == record and err.detail["record"] == record
            return handled

    return Check()


# ------------------------------------------------------------------------------------------- facts
@pytest.mark.parametrize("fact", [Fact("in", ("red_block", "target_bin")), Fact("handempty"),
                                  Fact("holding", ("?g", "?b"))])
def test_fact_round_trips_through_its_state_node(fact):
    node = records.state_node(fact, scope="pddl:d/p")
    assert node.labels == ("State",) and node.properties["scope"] == "pddl:d/p"
    assert records.fact_of(node) == fact
    assert records.state_node(records.fact_of(node), scope="pddl:d/p") == node
    assert node.uuid == records.state_uuid(fact, "pddl:d/p") != records.state_uuid(fact)


def test_domain_states_round_trip_and_current_flags_give_the_facts(domain):
    nodes, rels = domain
    for node in labelled(nodes, "State"):
        assert records.state_node(records.fact_of(node)) == node
    facts = records.current_facts(nodes, rels)
    assert Fact("on", ("red_block", "table")) in facts and Fact("gripper_empty", ("gripper",)) in facts
    uuids = records.domain_uuids(nodes)
    move = records.state_move(facts, facts[1:], uuids)
    assert [(r.end, r.properties["current"]) for r in move.upsert_rels] == [(records.state_uuid(facts[0]), False)]



def test_a_loaded_scene_replaces_the_facts_current_before(domain):
    nodes, rels = domain
    change = GraphChange(upsert_nodes=tuple(nodes), upsert_rels=tuple(rels))
    uuids = records.domain_uuids(nodes)
    earlier = Fact("holding", ("gripper", "red_block"))
    scene = records.current_facts(nodes, rels)
    replaced = records.replacing_current(change, (earlier, scene[0]), uuids)
    assert replaced.upsert_nodes == change.upsert_nodes
    assert replaced.upsert_rels[len(rels):] == (
        RelRecord("HAS_STATE", uuids["gripper"], records.state_uuid(earlier), {"current": False}),)
    assert records.current_facts(replaced.upsert_nodes, replaced.upsert_rels) == scene
    with raises_naming("args"):
        records.fact_of(NodeRecord(UUID, ("State",), {"predicate": "on", "args": "red_block"}))
    with raises_naming("predicate", record=UUID):
        records.fact_of(NodeRecord(UUID, ("State",), {"args": ["a"]}))
    with raises_naming("predicate"):
        records.fact_of(NodeRecord(UUID, ("State",), {"predicate": 3, "args": []}))
    with raises_naming("HAS_STATE", record="unicorn"):
        records.state_records([Fact("on", ("unicorn", "table"))], {}, current=True)


# ---------------------------------------------------------------------------- entities and concepts
def test_domain_entities_round_trip_with_typed_geometry(domain):
    nodes, rels = domain
    concept_uuids = records.uuids_by_name(nodes, "Concept")
    views = {e.name: e for e in records.entities(nodes, rels)}
    red = views["red_block"]
    assert red.kind == "Block" and red.ancestors == ("Block", "Place", "Object") and red.is_a("Place")
    assert red.position == (-0.15, 0.15, 0.42) and red.size == (0.04, 0.04, 0.04)
    assert (red.colour, red.mass, red.friction) == ("red", 0.05, 1.5)
    assert views["elsewhere"].position == (None, None, None) and views["elsewhere"].colour is None
    for node in labelled(nodes, "Entity"):
        view = views[node.properties["name"]]
        back, is_a = records.entity_records(view, concept_uuids)
        assert back == node
        assert len(is_a) == 1 and is_a[0] in rels


def test_an_entity_view_round_trips_through_its_records(domain):
    nodes, rels = domain
    concept_uuids = records.uuids_by_name(nodes, "Concept")
    wall = EntityView(uuid=UUID, name="wall", kind="Obstacle", position=(0.1, None, 0.5), size=(0.04, 0.25, 0.25),
                      colour="grey", description="a wall", synonyms=("barrier",))
    node, is_a = records.entity_records(wall, concept_uuids)
    (back,) = [e for e in records.entities(nodes + (node,), rels + is_a) if e.name == "wall"]
    assert back == msgspec.structs.replace(wall, ancestry=(("Obstacle",), ("Object",)))
    untyped, none = records.entity_records(msgspec.structs.replace(wall, kind=None), concept_uuids)
    assert none == () and records.entity_view(untyped, Taxonomy([untyped], [])).kind is None
    with raises_naming("IS_A", record="wall"):
        records.entity_records(msgspec.structs.replace(wall, kind="Unicorn"), concept_uuids)


def test_concepts_round_trip_and_the_taxonomy_walks_up_by_levels(domain):
    nodes, rels = domain
    concept_uuids = records.uuids_by_name(nodes, "Concept")
    views = {c.name: c for c in records.concepts(nodes, rels)}
    assert views["Cup"].parent == "Container" and views["Cup"].synonyms == ("mug", "beaker")
    for node in labelled(nodes, "Concept"):
        back, is_a = records.concept_records(views[node.properties["name"]], concept_uuids)
        assert back == node and all(r in rels for r in is_a)
    # a subtype with two parents: both at level 1, their common parent once at level 2
    cube = ConceptView("0a1b2c3d-4e5f-4a6b-8c7d-9e0f1a2b3c4d", "Cube")
    node, _ = records.concept_records(cube, concept_uuids)
    extra = (RelRecord("IS_A", cube.uuid, concept_uuids["Block"]), RelRecord("IS_A", cube.uuid, concept_uuids["Bin"]))
    taxonomy = Taxonomy(nodes + (node,), rels + extra)
    assert taxonomy.levels(cube.uuid) == (("Bin", "Block"), ("Place",), ("Object",))
    assert taxonomy.type_of(cube.uuid) == "Bin"


def test_malformed_entities_name_the_property(domain):
    nodes, rels = domain
    red = next(n for n in nodes if n.properties.get("name") == "red_block")
    cases = [(with_props(red, position_x="far"), "position_x"), (with_props(red, size_z=True), "size_z"),
             (with_props(red, mass=float("nan")), "mass"), (with_props(red, colour=3), "colour"),
             (with_props(red, synonyms=["cube", 2]), "synonyms"), (with_props(red, name=None), "name")]
    for bad, prop in cases:
        with raises_naming(prop, record=red.uuid if prop == "name" else "red_block"):
            records.entities([bad], rels)


# ---------------------------------------------------------------------------- schemas and the model
def test_domain_schemas_round_trip(domain):
    nodes, rels = domain
    index = _Index(list(nodes), list(rels))
    concept_uuids = records.uuids_by_name(nodes, "Concept")
    for node in labelled(nodes, "ProcessSchema"):
        schema = records.schema_of(node, index)
        assert schema.requires and schema.causes and schema.cost == node.properties["cost"]
        written, written_rels = records.schema_records(schema, scoped_uuid("test"), concept_uuids)
        assert written[0].properties == node.properties
        again = records.schema_of(written[0], _Index(list(nodes) + written, list(rels) + written_rels))
        assert again == schema


SCHEMA = Schema(
    name="Stack", parameters=(Parameter("?g", "Gripper"), Parameter("?a", "Block"), Parameter("?b", "Block")),
    requires=(Fact("clear", ("?b",)), Fact("holding", ("?g", "?a"))), requires_not=(Fact("on", ("?a", "?b")),),
    causes=(Fact("on", ("?a", "?b")),), deletes=(Fact("clear", ("?b",)), Fact("holding", ("?g", "?a"))),
    distinct=(("?a", "?b"),), equal=(("?g", "gripper"),), cost=2.5, description="put a block on another")

MODEL = DomainModel(
    name="stacking",
    types=(TypeDef("Block", "Object"), TypeDef("Gripper", "Object"), TypeDef("Object")),
    schemas=(SCHEMA,),
    entities=(Entity("a", "Block"), Entity("b", "Block"), Entity("gripper", "Gripper")),
    facts=(Fact("clear", ("b",)), Fact("holding", ("gripper", "a"))),
)


def test_a_domain_model_round_trips_with_costs_negative_preconditions_and_constraints():
    change, uuids = records.model_change(MODEL, "pddl:stacking/p1")
    assert all(n.properties["scope"] == "pddl:stacking/p1" for n in change.upsert_nodes)
    back = records.domain_model(change.upsert_nodes, change.upsert_rels, name="stacking")
    assert back.schemas == (SCHEMA,)
    assert back.types == tuple(sorted(MODEL.types + (TypeDef("_World"),), key=lambda t: t.name))
    assert back.entities == MODEL.entities + (Entity(records.WORLD, "_World"),)  # in their order
    assert back.facts == MODEL.facts
    assert {p.name for p in back.predicates} == {"clear", "holding", "on"}
    assert set(uuids) == {"a", "b", "gripper", records.WORLD, "Stack"}
    assert records.domain_uuids(change.upsert_nodes) == uuids
    again, _ = records.model_change(back, "pddl:stacking/p1")
    assert {n.uuid: n for n in again.upsert_nodes} == {n.uuid: n for n in change.upsert_nodes}
    with raises_naming("IS_A", record="c"):
        records.model_change(msgspec.structs.replace(MODEL, entities=(Entity("c", "Cylinder"),)), "s")


def test_a_schema_without_cost_costs_one_and_malformed_schemas_name_the_property():
    change, _ = records.model_change(MODEL, "s")
    nodes, rels = list(change.upsert_nodes), list(change.upsert_rels)
    (schema,) = labelled(nodes, "ProcessSchema")
    rest = [n for n in nodes if n is not schema]
    cheap = with_props(schema, cost=None)
    assert records.domain_model(rest + [cheap], rels).schemas[0].cost == 1.0
    for bad, prop in [(with_props(schema, cost="free"), "cost"), (with_props(schema, constraints=["?a < ?b"]),
                                                                   "constraints")]:
        with raises_naming(prop, record="Stack"):
            records.domain_model(rest + [bad], rels)
    untyped = [r for r in rels if not (r.type == "IS_A" and r.start == scoped_uuid("s")("param:Stack:?a"))]
    with raises_naming("HAS_PARAMETER", record="Stack"):
        records.domain_model(nodes, untyped)


# ------------------------------------------------------------------------------------------- plans
STEPS = (
    PlanStep(0, "Grasp", ("gripper", "a", "table"), requires=(Fact("clear", ("a",)),),
             causes=(Fact("holding", ("gripper", "a")),), deletes=(Fact("clear", ("a",)),)),
    PlanStep(1, "Stack", ("gripper", "a", "b"), cost=2.5, requires=(Fact("clear", ("b",)), Fact("holding", ("gripper", "a"))),
             requires_not=(Fact("on", ("a", "b")),), causes=(Fact("on", ("a", "b")),),
             deletes=(Fact("clear", ("b",)), Fact("holding", ("gripper", "a")))),
)
PLAN = Plan(steps=STEPS, precedes=(Ordering(0, 1),), cost=3.5)
GOAL = Goal(facts=(Fact("on", ("a", "b")),), facts_not=(Fact("clear", ("b",)),))


def _plan_records():
    model = msgspec.structs.replace(MODEL, schemas=MODEL.schemas + (Schema("Grasp"),), facts=(Fact("clear", ("a",)),
                                                                                           Fact("clear", ("b",))))
    _, uuids = records.model_change(model, "")
    uuids["Grasp"] = UUID
    plan_id = records.new_id()
    header = PlanHeader.new(plan_id, PLAN, GOAL, goal_id="goal-7")
    return header, records.plan_change(header, PLAN, model, uuids)


def test_a_plan_round_trips_through_its_records():
    header, change = _plan_records()
    plan_id = header.plan_id
    stored = records.stored_plan(plan_id, change.upsert_nodes, change.upsert_rels)
    assert stored == StoredPlan(header, tuple(StoredStep(s) for s in STEPS), ((0, 1),))
    assert stored.header.goal_id == "goal-7" and stored.header.goal == GOAL and stored.header.cost == 3.5
    # the records of the stored value are the records it was read from
    assert records.plan_node(stored.header) == change.upsert_nodes[0]
    assert [records.step_node(plan_id, s) for s in stored.steps] == list(change.upsert_nodes[1:3])
    # a status change rewrites the plan and a step; reading back gives the new statuses
    failed = msgspec.structs.replace(header, status="failed", description="talos went away")
    update = records.status_change(failed, [StoredStep(STEPS[1], "failed", "no reply")])
    nodes = {n.uuid: n for n in change.upsert_nodes} | {n.uuid: n for n in update.upsert_nodes}
    again = records.stored_plan(plan_id, nodes.values(), change.upsert_rels)
    assert again.header == failed and again.steps[1] == StoredStep(STEPS[1], "failed", "no reply")
    assert records.plan_headers(list(nodes.values())) == (failed,)
    # a step's typed failure round-trips with its numbers
    slip = Slipped(body="a", distance=0.0184, tolerance=0.005, at_time=5.24, into_step_s=0.16, tool_speed=1.2)
    node = records.step_node(plan_id, StoredStep(STEPS[1], "failed", "slipped", slip, "rehearsal"))
    nodes[node.uuid] = node
    again = records.stored_plan(plan_id, nodes.values(), change.upsert_rels).steps[1]
    assert (again.failure, again.failed_in) == (slip, "rehearsal")


def test_malformed_plans_name_the_property():
    header, change = _plan_records()
    plan_node, step, *rest = change.upsert_nodes
    cases = [(with_props(plan_node, status="lost"), step, "status", plan_node.properties["name"]),
             (with_props(plan_node, goal=["on(a, b"]), step, "goal", plan_node.properties["name"]),
             (with_props(plan_node, goal_id=7), step, "goal_id", plan_node.properties["name"]),
             (plan_node, with_props(step, index=None), "index", step.properties["name"]),
             (plan_node, with_props(step, index="0"), "index", step.properties["name"]),
             (plan_node, with_props(step, status="maybe"), "status", step.properties["name"]),
             (plan_node, with_props(step, failure='{"kind": "teleported"}'), "failure", step.properties["name"]),
             (plan_node, with_props(step, failed_in="dreams"), "failed_in", step.properties["name"])]
    for bad_plan, bad_step, prop, who in cases:
        with raises_naming(prop, record=who):
            records.stored_plan(header.plan_id, [bad_plan, bad_step, *rest], change.upsert_rels)
    with raises_naming("labels"):
        records.stored_plan(UUID, change.upsert_nodes, change.upsert_rels)
