"""The commit path's order of work: a change is validated without holding up other commits, and checked
again when another commit changed its neighbourhood meanwhile (pure logic: the stores are fakes)."""

from __future__ import annotations

from logos_hcg_store.service import HcgService
from logos_shared.graph import GraphChange, Neighbourhood, NodeRecord, ValidationReport, Violation
from logos_shared.messages import hcg_store as msg

TARGET = NodeRecord("00000000-0000-4000-8000-000000000001", ("Concept",), {"name": "Target"})


class Graph:
    """What the service reads of the graph (the neighbourhood of any change) and writes to it."""

    def __init__(self) -> None:
        self.nodes = {TARGET.uuid: TARGET}
        self.applied: list[GraphChange] = []

    def commit_context(self, change: GraphChange) -> Neighbourhood:
        return Neighbourhood(nodes=tuple(self.nodes.values()))

    def apply(self, change: GraphChange) -> tuple[int, int, int, int]:
        self.applied.append(change)
        for uuid in change.delete_nodes:
            self.nodes.pop(uuid, None)
        return len(change.upsert_nodes), 0, len(change.delete_nodes), 0


class Index:
    def delete(self, uuids) -> None:
        pass

    def upsert(self, nodes) -> int:
        return len(nodes)


REFERS = GraphChange(upsert_nodes=(NodeRecord("00000000-0000-4000-8000-000000000002", ("Concept",),
                                              {"name": "Refers"}),))
DELETES = GraphChange(delete_nodes=(TARGET.uuid,))


def test_a_commit_landing_during_validation_is_seen_by_the_second_check():
    graph = Graph()
    checked: list[tuple[GraphChange, Neighbourhood]] = []
    other: list = []

    def validate(change: GraphChange, neighbourhood: Neighbourhood) -> ValidationReport:
        checked.append((change, neighbourhood))
        if change is REFERS and not other:
            other.append(service.commit(DELETES))  # lands while REFERS is being checked: no lock is held
        if change is REFERS and TARGET not in neighbourhood.nodes:
            return ValidationReport(conforms=False, violations=(
                Violation(focus_node=REFERS.upsert_nodes[0].uuid, path=None, message="Target is gone"),))
        return ValidationReport(conforms=True)

    service = HcgService(graph, Index(), validate, lambda event: None)
    outcome = service.commit(REFERS)
    assert isinstance(other[0], msg.Committed)
    assert isinstance(outcome, msg.Rejected) and outcome.violations[0].message == "Target is gone"
    assert [c for c, _ in checked] == [REFERS, DELETES, REFERS]
    assert graph.applied == [DELETES]


def test_a_commit_whose_neighbourhood_did_not_change_is_checked_once():
    graph = Graph()
    checked: list[GraphChange] = []
    service = HcgService(graph, Index(), lambda c, n: checked.append(c) or ValidationReport(conforms=True),
                         lambda event: None)
    assert isinstance(service.commit(REFERS), msg.Committed)
    assert checked == [REFERS] and graph.applied == [REFERS]
