"""A Milvus 2.3 standalone server for the tests, run with .venv-milvus's Python (scripts/setup makes it).

``milvus_server.py DIR PORT`` starts the server with its data and logs under DIR, the client port
PORT on 127.0.0.1 and every other port picked free; it writes DIR/ready once the server answers and
stops the server on SIGTERM or SIGINT.
"""

from __future__ import annotations

import signal
import sys
import threading
from pathlib import Path

from milvus import MilvusServer

# every component binds loopback (the package leaves them on the machine's first address)
COMPONENTS = ("rootCoord", "proxy", "queryCoord", "queryNode", "indexNode", "dataCoord", "dataNode")


def main(base_dir: str, port: int) -> int:
    server = MilvusServer(wait_for_started=True)
    server.set_base_dir(base_dir)
    server.listen_port = port
    server.config.extra_configs.update({f"{name}.ip": "127.0.0.1" for name in COMPONENTS})
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    server.start()
    try:
        (Path(base_dir) / "ready").write_text(f"http://127.0.0.1:{port}\n")
        stop.wait()
    finally:
        (Path(base_dir) / "ready").unlink(missing_ok=True)
        server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], int(sys.argv[2])))
