"""The hcg-store process: the only owner of the Neo4j driver and the Milvus client."""

from __future__ import annotations

import sys

import neo4j

from logos_shared.errors import Unavailable
from logos_shared.node import Node, run_node


class HcgStoreNode(Node):
    """Serves typed reads, semantic search and validated commits of the Hybrid Causal Graph."""

    service = "hcg-store"

    def on_configure(self) -> None:
        uri = self.config.neo4j_uri
        self.driver = neo4j.GraphDatabase.driver(uri, auth=self.config.neo4j_auth())
        try:
            self.driver.verify_connectivity()
        except (neo4j.exceptions.ServiceUnavailable, neo4j.exceptions.AuthError) as exc:
            self.driver.close()
            raise Unavailable(f"cannot reach Neo4j at {uri}: {exc}", uri=uri) from exc

    def on_cleanup(self) -> None:
        driver = getattr(self, "driver", None)
        if driver is not None:
            driver.close()

    def health_detail(self) -> dict[str, str]:
        return {"neo4j": self.config.neo4j_uri}


def main() -> int:
    return run_node(HcgStoreNode)


if __name__ == "__main__":
    sys.exit(main())
