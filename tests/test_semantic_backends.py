"""Milvus Lite and a Milvus standalone server give the same search results on the same nodes: the
pick-and-place domain and an imported PDDL problem, searched with scope and label filters."""

from __future__ import annotations

import uuid as uuid_mod
from pathlib import Path

import pytest

from logos_hcg_store.semantic import SemanticIndex
from logos_shared.embedding import CachedEmbedder, UniversalSentenceEncoder, node_text
from logos_shared.messages import hcg_store as hcg
from logos_shared.ontology import default_domain_path, load_domain, load_ontology

PDDL = Path(__file__).resolve().parent / "data" / "pddl"


def blocks_scope_and_nodes():
    from logos_sophia import pddl_import
    from logos_sophia.planning import pddl

    problem = pddl.parse_problem((PDDL / "blocks" / "probBLOCKS-4-0.pddl").read_text())
    model, goal = pddl.to_model(pddl.parse_domain((PDDL / "blocks" / "domain.pddl").read_text()), problem)
    scope = pddl_import.scope_of(model, problem.name)
    change, _ = pddl_import.import_change(model, goal, scope)
    return scope, change.upsert_nodes


@pytest.fixture(scope="module")
def indexes(tmp_path_factory, milvus_server):
    """The same nodes in a Milvus Lite index and in a Milvus server index."""
    scope, imported = blocks_scope_and_nodes()
    nodes = [*load_domain(default_domain_path()).upsert_nodes, *imported]
    embedder = CachedEmbedder(UniversalSentenceEncoder())
    ontology = load_ontology()
    lite = SemanticIndex(str(tmp_path_factory.mktemp("compare") / "milvus.db"), "compare", embedder, ontology)
    server = SemanticIndex(milvus_server, f"compare_{uuid_mod.uuid4().hex}", embedder, ontology)
    try:
        named = sum(1 for n in nodes if node_text(n))
        assert lite.upsert(nodes) == named and server.upsert(nodes) == named
        yield scope, lite, server
    finally:
        server.client.drop_collection(server.collection)
        server.close()
        lite.close()


QUERIES = [
    ("the red block", ("Entity",)),
    ("put a block into the bin", ()),
    ("grasp", ("ProcessSchema",)),
    ("on the table", ("State", "Concept")),
    ("stack a block on another", ()),
]


@pytest.mark.parametrize("text,labels", QUERIES)
@pytest.mark.parametrize("where", ["world", "pddl", "all"])
def test_lite_and_server_find_the_same_nodes(indexes, text, labels, where):
    scope, lite, server = indexes
    selector = {"world": hcg.WorldScope(), "pddl": hcg.PddlScope(name=scope), "all": hcg.AllScopes()}[where]
    a = lite.search(text, 10, labels, selector)
    b = server.search(text, 10, labels, selector)
    assert a, "the query found nothing: it proves nothing"
    assert [h.score for h in a] == pytest.approx([h.score for h in b], abs=1e-3)
    # equal scores may come in either order; everything above the last score is the same set
    last = a[-1].score
    assert {h.uuid for h in a if h.score > last + 1e-3} == {h.uuid for h in b if h.score > last + 1e-3}
    for hits in (a, b):
        if where != "all":
            assert {h.scope for h in hits} == {scope if where == "pddl" else ""}
        if labels:  # a label or a subclass of one: the node's labels hold its superclasses
            assert all(set(labels) & set(h.labels) for h in hits)
