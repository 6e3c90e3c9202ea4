# The stores and the router as their vendors ship them, for deployments that do not use the embedded
# defaults. Every port is published on loopback only. Point LOGOS at them with:
#   LOGOS_NEO4J_URI=bolt://127.0.0.1:7687 LOGOS_NEO4J_PASSWORD=...   (hcg-store)
#   LOGOS_MILVUS_URI=http://127.0.0.1:19530                          (hcg-store)
#   LOGOS_ZENOH_ENDPOINT=tcp/127.0.0.1:7447                          (every service)
# Set NEO4J_PASSWORD in the environment (or an .env file beside this one) before `docker compose up`.
name: logos

services:
  neo4j:
    image: neo4j:5.26-community
    environment:
      NEO4J_AUTH: "neo4j/${NEO4J_PASSWORD:?set NEO4J_PASSWORD}"
      NEO4J_server_memory_heap_max__size: 1G
    ports:
      - "127.0.0.1:7687:7687"
      - "127.0.0.1:7474:7474"
    volumes:
      - neo4j-data:/data

  etcd:
    image: quay.io/coreos/etcd:v3.5.18
    environment:
      ETCD_AUTO_COMPACTION_MODE: revision
      ETCD_AUTO_COMPACTION_RETENTION: "1000"
      ETCD_QUOTA_BACKEND_BYTES: "4294967296"
    command: etcd -advertise-client-urls=http://etcd:2379 -listen-client-urls=http://0.0.0.0:2379 --data-dir /etcd
    volumes:
      - etcd-data:/etcd

  minio:
    image: minio/minio:RELEASE.2024-12-18T13-15-44Z
    command: minio server /minio_data
    volumes:
      - minio-data:/minio_data

  milvus:
    image: milvusdb/milvus:v2.5.4
    command: ["milvus", "run", "standalone"]
    environment:
      ETCD_ENDPOINTS: etcd:2379
      MINIO_ADDRESS: minio:9000
    depends_on: [etcd, minio]
    ports:
      - "127.0.0.1:19530:19530"
    volumes:
      - milvus-data:/var/lib/milvus

  zenohd:
    image: eclipse/zenoh:1.10.2
    command: ["--listen", "tcp/0.0.0.0:7447", "--no-multicast-scouting"]
    ports:
      - "127.0.0.1:7447:7447"

volumes:
  neo4j-data:
  etcd-data:
  minio-data:
  milvus-data:
