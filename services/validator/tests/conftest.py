"""Fixtures for the validator tests: one ShapeValidator for the session, the pick-and-place domain as
records, and a small builder of plan records."""

from __future__ import annotations

import uuid as uuid_mod
from dataclasses import dataclass, field

import pytest

from logos_shared.graph import GraphChange, Neighbourhood, NodeRecord, RelRecord
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.records import fact_properties
from logos_shared.facts import Fact
from logos_validator import ShapeValidator


def new_uuid() -> str:
    return str(uuid_mod.uuid4())


@pytest.fixture(scope="session")
def validator() -> ShapeValidator:
    return ShapeValidator()


@dataclass
class Domain:
    """The pick-and-place domain as records, looked up by name."""

    change: GraphChange
    by_name: dict[str, NodeRecord] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for node in self.change.upsert_nodes:
            name = node.properties.get("name")
            if isinstance(name, str) and any(lab in node.labels for lab in ("Entity", "Concept", "ProcessSchema")):
                self.by_name[str(name)] = node

    def uuid(self, name: str) -> str:
        return self.by_name[name].uuid

    @property
    def neighbourhood(self) -> Neighbourhood:
        return Neighbourhood(nodes=self.change.upsert_nodes, rels=self.change.upsert_rels)

    def current_state(self, entity: str, fact: Fact) -> NodeRecord:
        """The State node of a current fact of an entity."""
        owner = self.uuid(entity)
        ends = {r.end for r in self.change.upsert_rels if r.type == "HAS_STATE" and r.start == owner}
        for node in self.change.upsert_nodes:
            if node.uuid in ends and node.properties.get("predicate") == fact.predicate \
                    and tuple(node.properties.get("args", [])) == fact.args:
                return node
        raise KeyError(str(fact))


@pytest.fixture(scope="session")
def domain() -> Domain:
    return Domain(load_domain(default_domain_path()))


class PlanBuilder:
    """Builds the records of a plan: a Plan node, PlanSteps with grounded State nodes."""

    def __init__(self, domain: Domain) -> None:
        self.domain = domain
        self.plan = NodeRecord(new_uuid(), ("Plan",), {"name": "test plan", "status": "planned",
                                                       "goal": ["in(red_block, target_bin)"]})
        self.nodes: list[NodeRecord] = [self.plan]
        self.rels: list[RelRecord] = []
        self.states: dict[Fact, str] = {}

    def state(self, fact: Fact) -> str:
        """A State node for a fact (owned by its first argument), made once."""
        if fact not in self.states:
            node = NodeRecord(new_uuid(), ("State",), fact_properties(fact))
            self.nodes.append(node)
            self.rels.append(RelRecord("HAS_STATE", self.domain.uuid(fact.args[0]), node.uuid, {"current": False}))
            self.states[fact] = node.uuid
        return self.states[fact]

    def step(self, action: str, args: list[str], requires: list[str], causes: list[str],
             deletes: list[str] = (), performer: str = "gripper", t: float | None = None,
             props: dict | None = None) -> str:
        properties = {"name": f"{action}({', '.join(args)})", "action": action, "args": list(args),
                      "status": "planned"}
        if t is not None:
            properties["planned_time"] = t
        properties.update(props or {})
        node = NodeRecord(new_uuid(), ("Process", "PlanStep"), properties)
        self.nodes.append(node)
        self.rels.append(RelRecord("HAS_STEP", self.plan.uuid, node.uuid))
        self.rels.append(RelRecord("INSTANCE_OF", node.uuid, self.domain.uuid(action)))
        self.rels.append(RelRecord("PERFORMED_BY", node.uuid, self.domain.uuid(performer)))
        for kind, facts in (("REQUIRES", requires), ("CAUSES", causes), ("DELETES", deletes)):
            for text in facts:
                self.rels.append(RelRecord(kind, node.uuid, self.state(Fact.parse(text))))
        return node.uuid

    def precedes(self, a: str, b: str) -> None:
        self.rels.append(RelRecord("PRECEDES", a, b))


def pick_and_place_plan(domain: Domain) -> tuple[PlanBuilder, list[str]]:
    """The four-step plan that puts red_block in target_bin."""
    p = PlanBuilder(domain)
    s1 = p.step("MoveToPreGrasp", ["gripper", "home", "red_block"],
                ["arm_at(gripper, home)", "gripper_empty(gripper)"], ["arm_at(gripper, red_block)"],
                ["arm_at(gripper, home)"], t=0.0)
    s2 = p.step("Grasp", ["gripper", "red_block", "table"],
                ["arm_at(gripper, red_block)", "gripper_empty(gripper)", "on(red_block, table)"],
                ["holding(gripper, red_block)"], ["gripper_empty(gripper)", "on(red_block, table)"], t=2.0)
    s3 = p.step("MoveToPlace", ["gripper", "red_block", "red_block", "target_bin"],
                ["holding(gripper, red_block)", "arm_at(gripper, red_block)"], ["arm_at(gripper, target_bin)"],
                ["arm_at(gripper, red_block)"], t=4.0)
    s4 = p.step("Release", ["gripper", "red_block", "target_bin"],
                ["holding(gripper, red_block)", "arm_at(gripper, target_bin)"],
                ["in(red_block, target_bin)", "gripper_empty(gripper)"], ["holding(gripper, red_block)"], t=6.0)
    p.precedes(s1, s2)
    p.precedes(s2, s3)
    p.precedes(s3, s4)
    return p, [s1, s2, s3, s4]


@pytest.fixture
def plan(domain: Domain) -> tuple[PlanBuilder, list[str]]:
    return pick_and_place_plan(domain)


def _find(report, *, focus: str | None = None, shape: str | None = None, path: str | None = None):
    """The violations of a report matching all the given fields."""
    return [v for v in report.violations
            if (focus is None or v.focus_node == focus)
            and (shape is None or v.shape == shape)
            and (path is None or v.path == path)]


@pytest.fixture(scope="session")
def find():
    return _find


@pytest.fixture
def new_plan(domain: Domain):
    return lambda: PlanBuilder(domain)
