"""A small service used by the bus tests: it echoes, sleeps, raises and publishes on request."""

from __future__ import annotations

import sys
import time

from logos_shared.errors import NotFound
from logos_shared.messages.base import Endpoint, Message, Topic
from logos_shared.node import Node, run_node

SERVICE = "echo"


class EchoRequest(Message, tag="echo_request"):
    text: str
    delay_s: float = 0.0
    fail: str = ""
    """'' to echo, 'raise' for a plain exception, 'not_found' for a typed error."""
    publish: int = 0
    """Publish this many `Echoed` events before replying."""


class EchoReply(Message, tag="echo_reply"):
    text: str
    served_by: str


class Echoed(Message, tag="echoed"):
    seq: int
    text: str


ECHO = Endpoint(SERVICE, "echo", EchoRequest, EchoReply)
ECHOED = Topic("echo/echoed", Echoed)


class EchoNode(Node):
    """Echo test service."""

    service = SERVICE

    def on_configure(self) -> None:
        self.serve(ECHO, self.echo)

    def echo(self, req: EchoRequest) -> EchoReply:
        if req.delay_s:
            time.sleep(req.delay_s)
        if req.fail == "raise":
            raise RuntimeError(f"asked to fail on {req.text!r}")
        if req.fail == "not_found":
            raise NotFound(f"nothing called {req.text!r}", name=req.text)
        for i in range(req.publish):
            self.bus.publish(ECHOED, Echoed(seq=i, text=req.text))
        return EchoReply(text=req.text, served_by=self.instance)


if __name__ == "__main__":
    sys.exit(run_node(EchoNode))
