"""The in-memory exact index that answers searches on Milvus Lite: the same hits as a brute-force
cosine search over the same rows with the same filters, through adds, replacements and removals."""

from __future__ import annotations

import numpy as np
import pytest

from logos_hcg_store.exact import Entry, ExactIndex

SCOPES = ("", "pddl:a/p1", "pddl:a/p2")
KINDS = ("Entity", "State", "Step", "Concept")


def brute(rows: dict[str, tuple[Entry, np.ndarray]], query, limit, kinds, scope):
    q = query / np.linalg.norm(query)
    scored = [(float(v @ q / np.linalg.norm(v)), e) for e, v in rows.values()
              if (scope is None or e.scope == scope) and (kinds is None or e.kind in kinds)]
    return sorted(scored, key=lambda s: -s[0])[:limit]


def test_exact_search_matches_brute_force_through_changes():
    rng = np.random.default_rng(7)
    index = ExactIndex(8)
    rows: dict[str, tuple[Entry, np.ndarray]] = {}

    def put(n: int) -> None:
        entries = [Entry(f"u{rng.integers(400)}", "x", SCOPES[rng.integers(3)], KINDS[rng.integers(4)], ())
                   for _ in range(n)]
        entries = list({e.uuid: e for e in entries}.values())
        vectors = rng.standard_normal((len(entries), 8)).astype(np.float32)
        index.put(entries, vectors)
        rows.update({e.uuid: (e, v) for e, v in zip(entries, vectors)})

    put(300)
    for round_ in range(6):
        gone = [u for u in list(rows) if rng.random() < 0.2]
        index.remove([*gone, "never-there"])
        for u in gone:
            del rows[u]
        put(60)  # new nodes, and nodes moved to another scope or kind
        assert index.uuids() == set(rows)
        for kinds, scope in [(None, ""), ({"Entity"}, ""), ({"State", "Step"}, None), (None, "pddl:a/p1"),
                             ({"Concept"}, "pddl:a/p2"), (None, None)]:
            query = rng.standard_normal(8)
            got = index.search(query, 10, kinds, scope)
            want = brute(rows, query, 10, kinds, scope)
            assert [e.uuid for _, e in got] == [e.uuid for _, e in want]
            assert [s for s, _ in got] == pytest.approx([s for s, _ in want], abs=1e-5)
            assert all((scope is None or e.scope == scope) and (kinds is None or e.kind in kinds) for _, e in got)


def test_filters_that_match_nothing_find_nothing():
    index = ExactIndex(3)
    index.put([Entry("a", "a", "", "Entity", ()), Entry("b", "b", "pddl:x/y", "State", ())], np.eye(3)[:2])
    assert index.search(np.ones(3), 5, {"Plan"}, None) == []
    assert index.search(np.ones(3), 5, None, "pddl:none") == []
    assert [e.uuid for _, e in index.search(np.ones(3), 5, {"State"}, None)] == ["b"]
    assert [e.uuid for _, e in index.search(np.ones(3), 5, None, "")] == ["a"]
    index.remove(["a"])
    assert index.search(np.ones(3), 5, None, "") == []


def test_reopened_lite_index_reads_its_copy_from_milvus(tmp_path):
    """A restarted hcg-store answers from what Milvus Lite holds, before any re-embedding."""
    from logos_hcg_store.semantic import SemanticIndex
    from logos_shared.embedding import CachedEmbedder, UniversalSentenceEncoder
    from logos_shared.messages import hcg_store as hcg
    from logos_shared.ontology import default_domain_path, load_domain, load_ontology

    embedder, ontology = CachedEmbedder(UniversalSentenceEncoder()), load_ontology()
    nodes = load_domain(default_domain_path()).upsert_nodes
    path = str(tmp_path / "milvus.db")
    first = SemanticIndex(path, "reopen", embedder, ontology)
    try:
        first.upsert(nodes)
        gone = next(n.uuid for n in nodes if n.uuid in first.uuids())
        first.delete([gone])
        queries = [("the red block", ("Entity",), hcg.WorldScope()), ("grasp", (), hcg.AllScopes())]
        before = [first.search(text, 5, labels, scope) for text, labels, scope in queries]
        uuids = first.uuids()
    finally:
        first.close()
    assert all(before) and gone not in uuids
    second = SemanticIndex(path, "reopen", embedder, ontology)
    try:
        assert not second.created
        assert second.uuids() == uuids
        assert [second.search(text, 5, labels, scope) for text, labels, scope in queries] == before
    finally:
        second.close()
