"""The hcg-store process: the only owner of the Neo4j driver and the Milvus client."""

from __future__ import annotations

import logging
import sys

import neo4j
from pymilvus import MilvusException

from logos_hcg_store.semantic import SemanticIndex
from logos_hcg_store.service import HcgService, ReindexJournal
from logos_hcg_store.store import GraphStore
from logos_shared.embedding import UniversalSentenceEncoder
from logos_shared.errors import Unavailable
from logos_shared.graph import GraphChange, Neighbourhood, ValidationReport
from logos_shared.messages import hcg_store as msg
from logos_shared.messages import validator as vmsg
from logos_shared.node import Node, run_node
from logos_shared.ontology import load_ontology

log = logging.getLogger("logos.hcg_store")


log = logging.getLogger("logos.hcg_store")

VALIDATION_TIMEOUT_S = 30.0
"""A large change (a whole domain) takes the validator longer than an ordinary call."""


class HcgStoreNode(Node):
    """Serves typed reads, semantic search and validated commits of the Hybrid Causal Graph."""

    service = msg.SERVICE

    def on_configure(self) -> None:
        logging.getLogger("neo4j.notifications").setLevel(logging.ERROR)
        uri = self.config.neo4j_uri
        self.driver = neo4j.GraphDatabase.driver(
            uri, auth=self.config.neo4j_auth(), max_transaction_retry_time=2.0, connection_timeout=3.0,
            connection_acquisition_timeout=5.0,
        )
        try:
            self.driver.verify_connectivity()
        except (neo4j.exceptions.ServiceUnavailable, neo4j.exceptions.AuthError) as exc:
            self.driver.close()
            raise Unavailable(f"cannot reach Neo4j at {uri}: {exc}", uri=uri) from exc
        store = GraphStore(self.driver, self.config.neo4j.database, load_ontology())
        store.ensure_schema()
        self.index = SemanticIndex(self.config.milvus_uri, self.config.milvus.collection, UniversalSentenceEncoder(),
                                   store.ontology)
        self.hcg = HcgService(store, self.index, self._validate, self._publish,
                              ReindexJournal(self.config.home_path / "hcg-store" / "reindex-pending"))
        # a commit cut short after its Neo4j transaction (a crash, a kill) left Milvus behind: catch up
        recovered = self.hcg.recover()
        log.info("Milvus reconciled with Neo4j: %d embedded, %d removed, %d nodes", recovered.embedded,
                 recovered.removed, recovered.total)
        hcg = self.hcg
        if self.index.created:  # a new home, or an index of an older layout: embed what Neo4j holds
            log.info("semantic index created; rebuilding it from Neo4j: %s", hcg.resync())
        self.serve(msg.GET_NODE, lambda r: msg.NodeReply(node=hcg.node(r.uuid)))
        self.serve(msg.GET_NEIGHBOURHOOD, lambda r: msg.Subgraph(*hcg.neighbourhood(r.uuid, r.depth)))
        self.serve(msg.FIND_CAUSES, lambda r: msg.Processes(processes=hcg.schemas_causing(r.state)))
        self.serve(msg.GET_REQUIREMENTS, lambda r: msg.Facts(facts=hcg.requirements(r.process)))
        self.serve(msg.GET_CURRENT_STATE, lambda r: msg.Facts(facts=hcg.current_states(r.entity, r.scope)))
        self.serve(msg.GET_DOMAIN_MODEL, lambda r: hcg.domain_model(r.scope))
        self.serve(msg.GET_ENTITIES, lambda r: msg.Subgraph(*hcg.entities(r.scope)))
        self.serve(msg.GET_CONCEPTS, lambda r: msg.Subgraph(*hcg.concepts(r.scope)))
        self.serve(msg.QUERY, hcg.query)
        self.serve(msg.LIST_PLANS, lambda r: msg.Subgraph(nodes=hcg.plans()))
        self.serve(msg.GET_PLAN, lambda r: msg.Subgraph(*hcg.plan(r.plan)))
        self.serve(msg.SEARCH, lambda r: msg.SearchReply(hits=hcg.search(r.text, r.limit, r.labels, r.scope)))
        self.serve(msg.RESYNC, lambda r: hcg.resync())
        self.serve(msg.COMMIT, lambda r: hcg.commit(r.change, r.reason))

    def serve(self, endpoint, handler):
        """Every handler reports a store that went away as `Unavailable`, naming it."""

        def guarded(request):
            try:
                return handler(request)
            except (neo4j.exceptions.ServiceUnavailable, neo4j.exceptions.SessionExpired) as exc:
                raise Unavailable(f"Neo4j is unreachable at {self.config.neo4j_uri}: {exc}",
                                  store="neo4j") from exc
            except MilvusException as exc:
                raise Unavailable(f"Milvus at {self.config.milvus_uri} failed: {exc}", store="milvus") from exc

        return super().serve(endpoint, guarded)

    def _publish(self, event: msg.ChangeEvent | msg.ChangeRejected) -> None:
        self.bus.publish(msg.CHANGES if isinstance(event, msg.ChangeEvent) else msg.REJECTIONS, event)

    def _validate(self, change: GraphChange, neighbourhood: Neighbourhood) -> ValidationReport:
        try:
            reply = self.bus.call(vmsg.VALIDATE_CHANGE, vmsg.ValidateChange(change=change, neighbourhood=neighbourhood),
                                  timeout=VALIDATION_TIMEOUT_S)
        except Unavailable as exc:
            raise Unavailable(f"the validator is unavailable, so nothing was written: {exc}") from exc
        return reply.report

    def on_cleanup(self) -> None:
        index = getattr(self, "index", None)
        if index is not None:
            index.close()
        driver = getattr(self, "driver", None)
        if driver is not None:
            driver.close()

    def health_detail(self) -> dict[str, str]:
        return {"neo4j": self.config.neo4j_uri, "milvus": self.config.milvus_uri}


def main() -> int:
    return run_node(HcgStoreNode)


if __name__ == "__main__":
    sys.exit(main())
