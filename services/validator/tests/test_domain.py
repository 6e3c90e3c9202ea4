"""The pick-and-place domain loads into records that conform to the shapes."""

from __future__ import annotations

from logos_shared.facts import Fact
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.records import fact_of


def test_domain_conforms(validator):
    report = validator.validate_domain(default_domain_path())
    assert report.conforms, report.violations


def test_domain_contents(domain):
    names = domain.by_name
    for entity in ("gripper", "table", "red_block", "blue_block", "green_block", "target_bin", "home", "camera"):
        assert "Entity" in names[entity].labels
    for schema in ("MoveToPreGrasp", "Grasp", "MoveToPlace", "MoveToPlaceViaWaypoint", "Release"):
        assert "ProcessSchema" in names[schema].labels
        assert names[schema].properties["action"] == schema
    assert names["MoveToPlaceViaWaypoint"].properties["cost"] == 1.5
    red = names["red_block"].properties
    assert red["size_x"] == red["size_y"] == red["size_z"] == 0.04
    assert red["mass"] == 0.05 and red["colour"] == "red"
    for block in ("red_block", "blue_block", "green_block"):
        p = names[block].properties
        assert abs(p["position_x"]) <= 0.4 and abs(p["position_y"]) <= 0.4
    assert "mug" in names["Cup"].properties["synonyms"]


def _is_a(domain, name):
    by_uuid = {n.uuid: n for n in domain.change.upsert_nodes}
    out, todo = set(), [domain.uuid(name)]
    while todo:
        u = todo.pop()
        for r in domain.change.upsert_rels:
            if r.type == "IS_A" and r.start == u:
                out.add(by_uuid[r.end].properties["name"])
                todo.append(r.end)
    return out


def test_taxonomy(domain):
    assert _is_a(domain, "red_block") == {"Block", "Place", "Object"}
    assert _is_a(domain, "target_bin") == {"Bin", "Place", "Object"}
    assert _is_a(domain, "home") == {"Pose", "Place", "Object"}
    assert _is_a(domain, "table") == {"Table", "Surface", "Object"}
    assert "Gripper" in _is_a(domain, "gripper")
    assert "Gripper" not in _is_a(domain, "camera")
    assert _is_a(domain, "Cup") == {"Container", "Object"}


def test_initial_state(domain):
    by_uuid = {n.uuid: n for n in domain.change.upsert_nodes}
    current = {fact_of(by_uuid[r.end]) for r in domain.change.upsert_rels
               if r.type == "HAS_STATE" and r.properties.get("current")}
    assert current == {Fact.parse(t) for t in (
        "arm_at(gripper, home)", "gripper_empty(gripper)", "on(red_block, table)", "on(blue_block, table)",
        "on(green_block, table)", "clear(red_block)", "clear(blue_block)", "clear(green_block)")}


def _schema(domain, name):
    by_uuid = {n.uuid: n for n in domain.change.upsert_nodes}
    s = domain.uuid(name)
    out = {"REQUIRES": set(), "CAUSES": set(), "DELETES": set(), "params": []}
    for r in domain.change.upsert_rels:
        if r.start != s:
            continue
        if r.type in out:
            out[r.type].add(fact_of(by_uuid[r.end]))
        elif r.type == "HAS_PARAMETER":
            p = by_uuid[r.end]
            ptype = next(by_uuid[x.end].properties["name"] for x in domain.change.upsert_rels
                         if x.type == "IS_A" and x.start == p.uuid)
            out["params"].append((p.properties["index"], p.properties["name"], ptype))
    out["params"] = [x[1:] for x in sorted(out["params"])]
    return out


def test_schemas(domain):
    f = Fact.parse
    grasp = _schema(domain, "Grasp")
    assert grasp["params"] == [("?g", "Gripper"), ("?b", "Block"), ("?s", "Surface")]
    assert grasp["REQUIRES"] == {f("arm_at(?g, ?b)"), f("gripper_empty(?g)"), f("on(?b, ?s)"), f("clear(?b)")}
    assert grasp["CAUSES"] == {f("holding(?g, ?b)")}
    assert grasp["DELETES"] == {f("gripper_empty(?g)"), f("on(?b, ?s)")}
    pre = _schema(domain, "MoveToPreGrasp")
    assert pre["params"] == [("?g", "Gripper"), ("?from", "Place"), ("?b", "Block")]
    assert pre["CAUSES"] == {f("arm_at(?g, ?b)")} and pre["DELETES"] == {f("arm_at(?g, ?from)")}
    assert domain.by_name["MoveToPreGrasp"].properties["constraints"] == ["?from != ?b"]
    for name in ("MoveToPlace", "MoveToPlaceViaWaypoint"):
        s = _schema(domain, name)
        assert s["params"] == [("?g", "Gripper"), ("?b", "Block"), ("?from", "Place"), ("?c", "Bin")]
        assert s["REQUIRES"] == {f("holding(?g, ?b)"), f("arm_at(?g, ?from)")}
        assert s["CAUSES"] == {f("arm_at(?g, ?c)")} and s["DELETES"] == {f("arm_at(?g, ?from)")}
        assert domain.by_name[name].properties["constraints"] == ["?from != ?c"]
    rel = _schema(domain, "Release")
    assert rel["params"] == [("?g", "Gripper"), ("?b", "Block"), ("?c", "Bin")]
    assert rel["CAUSES"] == {f("in(?b, ?c)"), f("gripper_empty(?g)")}
    assert rel["DELETES"] == {f("holding(?g, ?b)")}
    stack = _schema(domain, "Stack")
    assert stack["params"] == [("?g", "Gripper"), ("?b", "Block"), ("?from", "Place"), ("?t", "Block")]
    assert stack["REQUIRES"] == {f("holding(?g, ?b)"), f("arm_at(?g, ?from)"), f("clear(?t)")}
    assert stack["CAUSES"] == {f("on(?b, ?t)"), f("gripper_empty(?g)"), f("arm_at(?g, elsewhere)")}
    assert stack["DELETES"] == {f("holding(?g, ?b)"), f("arm_at(?g, ?from)"), f("clear(?t)")}
    unstack = _schema(domain, "Unstack")
    assert unstack["CAUSES"] == {f("holding(?g, ?b)"), f("clear(?u)")}
    assert domain.by_name["Unstack"].properties["constraints"] == ["?b != ?u"]


def test_stable_identifiers():
    a = load_domain(default_domain_path())
    b = load_domain(default_domain_path())
    assert a == b
    red = next(n for n in a.upsert_nodes if n.properties.get("name") == "red_block")
    assert red.uuid == "51e97341-697a-4342-8b53-b032cd2d5b99"
