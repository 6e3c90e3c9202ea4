"""Every shape of ontology/shapes.ttl: a good example conforms and a known-bad one is rejected with the
right focus node and path."""

from __future__ import annotations

import uuid as uuid_mod

import pytest

from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, NodeRecord, RelRecord


def uid() -> str:
    return str(uuid_mod.uuid4())


def block(**props) -> NodeRecord:
    base = {"name": "yellow_block", "position_x": 0.1, "position_y": -0.1, "position_z": 0.42,
            "size_x": 0.04, "size_y": 0.04, "size_z": 0.04, "mass": 0.05, "friction": 1.5, "colour": "yellow"}
    base.update(props)
    return NodeRecord(uid(), ("Entity",), {k: v for k, v in base.items() if v is not None})


def new_entity(domain, node: NodeRecord, type_name: str = "Block", extra_rels=()) -> GraphChange:
    return GraphChange(upsert_nodes=(node,),
                       upsert_rels=(RelRecord("IS_A", node.uuid, domain.uuid(type_name)), *extra_rels))


def check(validator, domain, change):
    return validator.validate(change, domain.neighbourhood)


# ------------------------------------------------------------------------------------------------
# NodeShape: uuid pattern, single-valued names, date-times
# ------------------------------------------------------------------------------------------------
def test_node_good(validator, domain):
    report = check(validator, domain, new_entity(domain, block(created_at="2026-01-02T03:04:05Z")))
    assert report.conforms, report.violations


def test_node_bad_uuid_pattern(validator, domain, find):
    node = NodeRecord("NOT-A-UUID", ("Entity",), {"name": "x"})
    report = check(validator, domain, new_entity(domain, node))
    assert not report.conforms
    assert find(report, focus="NOT-A-UUID", shape="NodeShape", path="uuid")


def test_node_bad_timestamp(validator, domain, find):
    node = block(created_at="yesterday")
    report = check(validator, domain, new_entity(domain, node))
    assert not report.conforms
    assert find(report, focus=node.uuid, shape="NodeShape", path="created_at")


def test_node_name_must_be_a_string(validator, domain, find):
    node = block(name=7)
    report = check(validator, domain, new_entity(domain, node))
    assert find(report, focus=node.uuid, shape="NodeShape", path="name")


# ------------------------------------------------------------------------------------------------
# EntityShape: datatypes of coordinates, positive sizes and mass, typing, spatial links
# ------------------------------------------------------------------------------------------------
def test_entity_int_coordinates_are_doubles(validator, domain):
    # an int on an xsd:double property is a safe widening, not an error
    report = check(validator, domain, new_entity(domain, block(position_x=0, size_x=1)))
    assert report.conforms, report.violations


@pytest.mark.parametrize(
    "prop, value",
    [("position_x", "left"), ("position_z", True), ("size_x", 0.0), ("size_y", -0.04), ("size_z", "big"),
     ("mass", 0.0), ("mass", -1.0), ("friction", -0.1), ("friction", 0.0), ("friction", 5.01), ("colour", 3),
     ("payload", 0.0), ("payload", -1.0), ("grip_force", 0.0), ("firm_grip_force", -5.0), ("carry_speed", 0.0),
     ("slow_carry_speed", -0.1)],
)
def test_entity_bad_geometry(validator, domain, find, prop, value):
    node = block(**{prop: value})
    report = check(validator, domain, new_entity(domain, node))
    assert not report.conforms
    hits = find(report, focus=node.uuid, shape="EntityShape", path=prop)
    assert hits, report.violations
    assert all(v.severity == "Violation" for v in hits)


def test_entity_physical_properties_at_their_bounds_conform(validator, domain):
    node = block(friction=5.0, payload=0.001, grip_force=5.0, firm_grip_force=15.0, carry_speed=3.0,
                 slow_carry_speed=0.1)
    report = check(validator, domain, new_entity(domain, node))
    assert report.conforms, report.violations


def test_entity_needs_a_type(validator, domain, find):
    node = block()
    report = check(validator, domain, GraphChange(upsert_nodes=(node,)))
    assert find(report, focus=node.uuid, shape="EntityShape", path="IS_A")


def test_entity_is_a_must_be_a_concept(validator, domain, find):
    node = block()
    red = domain.uuid("red_block")
    change = GraphChange(upsert_nodes=(node,), upsert_rels=(RelRecord("IS_A", node.uuid, red),))
    report = check(validator, domain, change)
    hits = find(report, focus=node.uuid, shape="EntityShape", path="IS_A")
    assert hits and hits[0].value == red


def test_entity_located_at_an_entity(validator, domain, find):
    node = block()
    good = new_entity(domain, node, extra_rels=(RelRecord("LOCATED_AT", node.uuid, domain.uuid("table")),))
    assert check(validator, domain, good).conforms
    bad = new_entity(domain, node, extra_rels=(RelRecord("LOCATED_AT", node.uuid, domain.uuid("Table")),))
    report = check(validator, domain, bad)
    assert find(report, focus=node.uuid, shape="EntityShape", path="LOCATED_AT")


def test_entity_has_state_points_at_a_state(validator, domain, find):
    node = block()
    bad = new_entity(domain, node, extra_rels=(RelRecord("HAS_STATE", node.uuid, domain.uuid("Grasp"), {"current": True}),))
    report = check(validator, domain, bad)
    assert find(report, focus=node.uuid, shape="EntityShape", path="HAS_STATE")


# ------------------------------------------------------------------------------------------------
# ConceptShape
# ------------------------------------------------------------------------------------------------
def test_concept_good_and_bad(validator, domain, find):
    mug_rack = NodeRecord(uid(), ("Concept",), {"name": "Rack", "synonyms": ["shelf"]})
    good = GraphChange(upsert_nodes=(mug_rack,), upsert_rels=(RelRecord("IS_A", mug_rack.uuid, domain.uuid("Object")),))
    assert check(validator, domain, good).conforms

    nameless = NodeRecord(uid(), ("Concept",), {})
    report = check(validator, domain, GraphChange(upsert_nodes=(nameless,)))
    assert find(report, focus=nameless.uuid, shape="ConceptShape", path="name")

    both = NodeRecord(uid(), ("Concept", "Entity"), {"name": "thing"})
    report = check(validator, domain, GraphChange(
        upsert_nodes=(both,), upsert_rels=(RelRecord("IS_A", both.uuid, domain.uuid("Object")),)))
    assert find(report, focus=both.uuid, shape="ConceptShape", path=None)


def test_concept_is_a_entity_rejected(validator, domain, find):
    concept = NodeRecord(uid(), ("Concept",), {"name": "Odd"})
    change = GraphChange(upsert_nodes=(concept,), upsert_rels=(RelRecord("IS_A", concept.uuid, domain.uuid("gripper")),))
    report = check(validator, domain, change)
    assert find(report, focus=concept.uuid, shape="ConceptShape", path="IS_A")


# ------------------------------------------------------------------------------------------------
# StateShape: a State belongs to an Entity
# ------------------------------------------------------------------------------------------------
def test_state_owned_by_entity(validator, domain):
    state = NodeRecord(uid(), ("State",), {"name": "arm_at(gripper, red_block)", "predicate": "arm_at",
                                           "args": ["gripper", "red_block"], "observed_at": "2026-01-01T00:00:00+00:00"})
    change = GraphChange(upsert_nodes=(state,),
                         upsert_rels=(RelRecord("HAS_STATE", domain.uuid("gripper"), state.uuid, {"current": True}),))
    assert check(validator, domain, change).conforms


def test_state_without_owner(validator, domain, find):
    state = NodeRecord(uid(), ("State",), {"predicate": "arm_at", "args": ["gripper", "red_block"]})
    report = check(validator, domain, GraphChange(upsert_nodes=(state,)))
    assert not report.conforms
    assert find(report, focus=state.uuid, shape="StateShape", path="^HAS_STATE")


def test_state_owned_by_non_entity(validator, domain, find):
    state = NodeRecord(uid(), ("State",), {"predicate": "arm_at", "args": ["gripper", "red_block"]})
    change = GraphChange(upsert_nodes=(state,), upsert_rels=(RelRecord("HAS_STATE", domain.uuid("Gripper"), state.uuid),))
    report = check(validator, domain, change)
    assert find(report, focus=state.uuid, shape="StateShape", path="^HAS_STATE")


def test_state_needs_a_predicate(validator, domain, find):
    state = NodeRecord(uid(), ("State",), {"args": ["gripper"]})
    change = GraphChange(upsert_nodes=(state,), upsert_rels=(RelRecord("HAS_STATE", domain.uuid("gripper"), state.uuid),))
    report = check(validator, domain, change)
    assert find(report, focus=state.uuid, shape="StateShape", path="predicate")


# ------------------------------------------------------------------------------------------------
# StateTemplateShape
# ------------------------------------------------------------------------------------------------
def test_orphan_template(validator, domain, find):
    template = NodeRecord(uid(), ("StateTemplate",), {"predicate": "holding", "args": ["?g", "?b"]})
    report = check(validator, domain, GraphChange(upsert_nodes=(template,)))
    assert find(report, focus=template.uuid, shape="StateTemplateShape",
                path="^REQUIRES|^REQUIRES_NOT|^CAUSES|^DELETES|^PRECONDITION|^OPERAND|^IF|^THEN|^WHEN|^DERIVES")


def test_template_owned_by_entity(validator, domain, find):
    grasp = domain.by_name["Grasp"]
    template = NodeRecord(uid(), ("StateTemplate",), {"predicate": "holding", "args": ["?g", "?b"]})
    change = GraphChange(upsert_nodes=(template,), upsert_rels=(
        RelRecord("CAUSES", grasp.uuid, template.uuid),
        RelRecord("HAS_STATE", domain.uuid("gripper"), template.uuid)))
    report = check(validator, domain, change)
    assert find(report, focus=template.uuid, shape="StateTemplateShape", path="^HAS_STATE")


# ------------------------------------------------------------------------------------------------
# ProcessShape / ProcessSchemaShape / ParameterShape / TemplateParameterShape
# ------------------------------------------------------------------------------------------------
def schema_records(action: str | None = "Push", requires=True, causes=True, param_name="?g", template_arg="?g",
                   param_type="Gripper", domain=None, requires_not=False, deletes=False):
    schema = NodeRecord(uid(), ("Process", "ProcessSchema"),
                        {k: v for k, v in {"name": "Push", "action": action, "cost": 1.0}.items() if v is not None})
    param = NodeRecord(uid(), ("Parameter",), {"name": param_name, "index": 0})
    rels = [RelRecord("HAS_PARAMETER", schema.uuid, param.uuid), RelRecord("IS_A", param.uuid, domain.uuid(param_type))]
    nodes = [schema, param]
    templates = (("REQUIRES", requires, "gripper_empty", template_arg), ("REQUIRES_NOT", requires_not, "holding", "?g"),
                 ("CAUSES", causes, "pushed", "?g"), ("DELETES", deletes, "ready", "?g"))
    for rel, wanted, predicate, arg in templates:
        if wanted:
            template = NodeRecord(uid(), ("StateTemplate",), {"name": f"{predicate}({arg})", "predicate": predicate, "args": [arg]})
            nodes.append(template)
            rels.append(RelRecord(rel, schema.uuid, template.uuid))
    return schema, GraphChange(upsert_nodes=tuple(nodes), upsert_rels=tuple(rels))


def test_schema_good(validator, domain):
    _, change = schema_records(domain=domain)
    report = check(validator, domain, change)
    assert report.conforms, report.violations


def test_process_needs_action(validator, domain, find):
    schema, change = schema_records(action=None, domain=domain)
    report = check(validator, domain, change)
    assert find(report, focus=schema.uuid, shape="ProcessShape", path="action")


@pytest.mark.parametrize(("requires", "requires_not", "causes", "deletes"), [
    (False, False, True, False),  # no precondition at all
    (False, True, True, False),  # only a negative precondition
    (True, False, False, True),  # only a delete effect
    (False, True, False, True),  # only negative preconditions and only deletes
])
def test_process_needs_no_positive_precondition_or_add_effect(validator, domain, requires, requires_not, causes, deletes):
    _, change = schema_records(requires=requires, requires_not=requires_not, causes=causes, deletes=deletes,
                               domain=domain)
    report = check(validator, domain, change)
    assert report.conforms, report.violations


def test_process_needs_an_effect(validator, domain, find):
    schema, change = schema_records(causes=False, requires_not=True, domain=domain)
    report = check(validator, domain, change)
    assert find(report, focus=schema.uuid, shape="ProcessShape", path="CAUSES|DELETES|HAS_EFFECT")


def test_process_requires_not_points_at_a_condition(validator, domain, find):
    schema, change = schema_records(domain=domain)
    change = GraphChange(upsert_nodes=change.upsert_nodes,
                         upsert_rels=change.upsert_rels + (RelRecord("REQUIRES_NOT", schema.uuid, domain.uuid("red_block")),))
    report = check(validator, domain, change)
    hits = find(report, focus=schema.uuid, shape="ProcessShape", path="REQUIRES_NOT")
    assert hits and hits[0].value == domain.uuid("red_block")


def test_process_requires_points_at_a_condition(validator, domain, find):
    schema, change = schema_records(domain=domain)
    change = GraphChange(upsert_nodes=change.upsert_nodes,
                         upsert_rels=change.upsert_rels + (RelRecord("REQUIRES", schema.uuid, domain.uuid("red_block")),))
    report = check(validator, domain, change)
    hits = find(report, focus=schema.uuid, shape="ProcessShape", path="REQUIRES")
    assert hits and hits[0].value == domain.uuid("red_block")


@pytest.mark.parametrize("relation", ["REQUIRES", "REQUIRES_NOT"])
def test_schema_requires_a_template_not_a_state(validator, domain, find, relation):
    schema, change = schema_records(domain=domain)
    state = domain.current_state("gripper", Fact.parse("gripper_empty(gripper)"))
    change = GraphChange(upsert_nodes=change.upsert_nodes,
                         upsert_rels=change.upsert_rels + (RelRecord(relation, schema.uuid, state.uuid),))
    report = check(validator, domain, change)
    assert find(report, focus=schema.uuid, shape="ProcessSchemaShape", path=relation)


def test_schema_may_have_no_parameters(validator, domain):
    schema = NodeRecord(uid(), ("Process", "ProcessSchema"), {"name": "Reset", "action": "Reset", "cost": 1.0})
    post = NodeRecord(uid(), ("StateTemplate",), {"name": "reset()", "predicate": "reset", "args": []})
    change = GraphChange(upsert_nodes=(schema, post), upsert_rels=(RelRecord("CAUSES", schema.uuid, post.uuid),))
    report = check(validator, domain, change)
    assert report.conforms, report.violations


def test_schema_parameters_are_parameters(validator, domain, find):
    schema, change = schema_records(domain=domain)
    change = GraphChange(upsert_nodes=change.upsert_nodes,
                         upsert_rels=change.upsert_rels + (RelRecord("HAS_PARAMETER", schema.uuid, domain.uuid("red_block")),))
    report = check(validator, domain, change)
    assert find(report, focus=schema.uuid, shape="ProcessSchemaShape", path="HAS_PARAMETER")


def test_template_argument_must_be_a_parameter(validator, domain, find):
    schema, change = schema_records(template_arg="?x", domain=domain)
    report = check(validator, domain, change)
    hits = find(report, focus=schema.uuid, shape="TemplateParameterShape", path="REQUIRES")
    assert hits and hits[0].value == "?x"


def test_parameter_name_and_type(validator, domain, find):
    schema, change = schema_records(param_name="g", template_arg="g", domain=domain)
    param = next(n for n in change.upsert_nodes if "Parameter" in n.labels)
    report = check(validator, domain, change)
    assert find(report, focus=param.uuid, shape="ParameterShape", path="name")

    schema, change = schema_records(param_type="red_block", domain=domain)
    param = next(n for n in change.upsert_nodes if "Parameter" in n.labels)
    report = check(validator, domain, change)
    assert find(report, focus=param.uuid, shape="ParameterShape", path="IS_A")


def test_parameter_belongs_to_one_schema(validator, domain, find):
    param = NodeRecord(uid(), ("Parameter",), {"name": "?g", "index": 0})
    change = GraphChange(upsert_nodes=(param,), upsert_rels=(RelRecord("IS_A", param.uuid, domain.uuid("Gripper")),))
    report = check(validator, domain, change)
    assert find(report, focus=param.uuid, shape="ParameterShape", path="^HAS_PARAMETER|^BINDS")


# ------------------------------------------------------------------------------------------------
# Plans: PlanStepShape, PlanShape, PRECEDES (acyclic, timestamps), Grasp performer
# ------------------------------------------------------------------------------------------------
def test_plan_good(validator, domain, plan):
    builder, _steps = plan
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    assert report.conforms, report.violations


def test_grasp_by_camera_rejected(validator, domain, plan, find):
    builder, steps = plan
    grasp = steps[1]
    builder.rels = [RelRecord("PERFORMED_BY", grasp, domain.uuid("camera")) if (r.type == "PERFORMED_BY" and r.start == grasp) else r
                    for r in builder.rels]
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    assert not report.conforms
    hits = find(report, focus=grasp, shape="GraspPerformerShape", path="PERFORMED_BY")
    assert hits and hits[0].value == domain.uuid("camera")
    assert "camera" in hits[0].message
    # only the grasp step is at fault
    assert {v.focus_node for v in report.violations} == {grasp}


def test_move_by_camera_is_not_a_grasp(validator, domain, plan):
    # the performer rule is about Grasp steps only
    builder, steps = plan
    move = steps[0]
    builder.rels = [RelRecord("PERFORMED_BY", move, domain.uuid("camera")) if (r.type == "PERFORMED_BY" and r.start == move) else r
                    for r in builder.rels]
    assert validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood).conforms


def test_precedes_cycle_rejected(validator, domain, plan, find):
    builder, steps = plan
    builder.precedes(steps[3], steps[0])
    # equal planned times, so only the cycle is wrong
    builder.nodes = [NodeRecord(n.uuid, n.labels, {**n.properties, "planned_time": 1.0}) if n.uuid in steps else n
                     for n in builder.nodes]
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    assert not report.conforms
    cycle = find(report, shape="PrecedesAcyclicShape", path="PRECEDES")
    assert {v.focus_node for v in cycle} == set(steps)
    assert {v.shape for v in report.violations} == {"PrecedesAcyclicShape"}


def test_self_precedence_rejected(validator, domain, plan, find):
    builder, steps = plan
    builder.precedes(steps[2], steps[2])
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    assert find(report, focus=steps[2], shape="PrecedesAcyclicShape", path="PRECEDES")


def test_precedes_against_planned_time_rejected(validator, domain, plan, find):
    builder, steps = plan
    builder.nodes = [NodeRecord(n.uuid, n.labels, {**n.properties, "planned_time": 9.0}) if n.uuid == steps[1] else n
                     for n in builder.nodes]
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    assert not report.conforms
    hits = find(report, focus=steps[1], shape="PrecedesTimeShape", path="PRECEDES")
    assert hits and hits[0].value == steps[2]


@pytest.mark.parametrize("relation", ["REQUIRES", "REQUIRES_NOT"])
def test_step_requires_grounded_states(validator, domain, plan, find, relation):
    builder, steps = plan
    template = next(n for n in domain.change.upsert_nodes if "StateTemplate" in n.labels)
    builder.rels.append(RelRecord(relation, steps[0], template.uuid))
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    hits = find(report, focus=steps[0], shape="PlanStepShape", path=relation)
    assert hits and hits[0].value == template.uuid


def test_step_needs_schema_performer_and_plan(validator, domain, plan, find):
    builder, steps = plan
    builder.rels = [r for r in builder.rels if not (r.start == steps[0] and r.type in ("INSTANCE_OF", "PERFORMED_BY"))
                    and not (r.end == steps[0] and r.type == "HAS_STEP")]
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    paths = {v.path for v in find(report, focus=steps[0], shape="PlanStepShape")}
    assert {"INSTANCE_OF", "PERFORMED_BY", "^HAS_STEP"} <= paths


def test_step_instance_of_a_schema(validator, domain, plan, find):
    builder, steps = plan
    builder.rels.append(RelRecord("INSTANCE_OF", steps[0], domain.uuid("Gripper")))
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    assert find(report, focus=steps[0], shape="PlanStepShape", path="INSTANCE_OF")


def test_step_status_and_time(validator, domain, plan, find):
    builder, steps = plan
    builder.nodes = [NodeRecord(n.uuid, n.labels, {**n.properties, "status": "maybe", "planned_time": -1.0})
                     if n.uuid == steps[0] else n for n in builder.nodes]
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    assert find(report, focus=steps[0], shape="PlanStepShape", path="status")
    assert find(report, focus=steps[0], shape="PlanStepShape", path="planned_time")


def test_plan_shape(validator, domain, plan, find):
    builder, _ = plan
    bad = NodeRecord(builder.plan.uuid, ("Plan",), {**builder.plan.properties, "status": "pending", "cost": -2.0})
    builder.nodes = [bad if n.uuid == bad.uuid else n for n in builder.nodes]
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    assert find(report, focus=bad.uuid, shape="PlanShape", path="status")
    assert find(report, focus=bad.uuid, shape="PlanShape", path="cost")


def test_plan_has_step_points_at_steps(validator, domain, plan, find):
    builder, _ = plan
    builder.rels.append(RelRecord("HAS_STEP", builder.plan.uuid, domain.uuid("Grasp")))
    report = validator.validate_plan(builder.nodes, builder.rels, domain.neighbourhood)
    assert find(report, focus=builder.plan.uuid, shape="PlanShape", path="HAS_STEP")


def test_validate_plan_needs_one_plan(validator, domain, plan, find):
    builder, _ = plan
    nodes = [n for n in builder.nodes if "Plan" not in n.labels]
    report = validator.validate_plan(nodes, builder.rels, domain.neighbourhood)
    assert find(report, shape="PlanRecords")


# ------------------------------------------------------------------------------------------------
# ExistingNodeShape (dangling references) and RelationshipPropertyShape
# ------------------------------------------------------------------------------------------------
def test_reference_to_missing_node(validator, domain, find):
    node = block()
    ghost = uid()
    change = new_entity(domain, node, extra_rels=(RelRecord("LOCATED_AT", node.uuid, ghost),))
    report = check(validator, domain, change)
    assert not report.conforms
    assert find(report, focus=ghost, shape="ExistingNodeShape", path="rdf:type")


def test_relationship_from_missing_node(validator, domain, find):
    ghost = uid()
    change = GraphChange(upsert_rels=(RelRecord("HAS_STATE", ghost, domain.current_state(
        "red_block", Fact.parse("on(red_block, table)")).uuid),))
    report = check(validator, domain, change)
    assert find(report, focus=ghost, shape="ExistingNodeShape", path="rdf:type")


def test_deleting_a_referenced_node_is_dangling(validator, domain, find):
    state = domain.current_state("red_block", Fact.parse("on(red_block, table)"))
    report = check(validator, domain, GraphChange(delete_nodes=(state.uuid,)))
    assert not report.conforms
    assert find(report, focus=state.uuid, shape="ExistingNodeShape", path="rdf:type")


def test_deleting_a_node_with_its_relationships_conforms(validator, domain):
    state = domain.current_state("red_block", Fact.parse("on(red_block, table)"))
    rels = tuple(r for r in domain.change.upsert_rels if state.uuid in (r.start, r.end))
    assert rels
    report = check(validator, domain, GraphChange(delete_nodes=(state.uuid,), delete_rels=rels))
    assert report.conforms, report.violations


def test_relationship_property_datatype(validator, domain, find):
    gripper = domain.uuid("gripper")
    state = domain.current_state("gripper", Fact.parse("arm_at(gripper, home)"))
    good = GraphChange(upsert_rels=(RelRecord("HAS_STATE", gripper, state.uuid, {"current": True, "since": "2026-01-01T00:00:00Z"}),))
    assert check(validator, domain, good).conforms
    bad = GraphChange(upsert_rels=(RelRecord("HAS_STATE", gripper, state.uuid, {"current": True, "since": "a while ago"}),))
    report = check(validator, domain, bad)
    assert not report.conforms
    assert find(report, shape="RelationshipPropertyShape", path="since")
