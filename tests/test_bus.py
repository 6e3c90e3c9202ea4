"""The bus between separate OS processes: typed calls, typed errors, presence, pub/sub."""

from __future__ import annotations

import threading

import pytest
from support.echo_node import ECHO, ECHOED, EchoReply, EchoRequest
from support.waiting import wait_subscribed, wait_until

from logos_shared.errors import BadRequest, InternalError, NoSuchService, NotFound, Timeout, VersionMismatch
from logos_shared.messages.base import Endpoint, Message

ECHO_NODE = ["tests/support/echo_node.py"]


class MistypedEcho(Message, tag="echo_request"):
    """What a buggy client might send: the right tag, a field of the wrong type."""

    text: int


@pytest.fixture()
def echo(spawn):
    return spawn(ECHO_NODE, "echo")


def test_call_between_two_processes(bus, echo):
    reply = bus.call(ECHO, EchoRequest(text="hello"), timeout=5)
    assert isinstance(reply, EchoReply)
    assert reply.text == "hello"
    assert reply.served_by.endswith(str(echo.proc.pid))


def test_handler_exception_becomes_typed_error_and_server_keeps_serving(bus, echo):
    with pytest.raises(InternalError) as info:
        bus.call(ECHO, EchoRequest(text="boom", fail="raise"), timeout=5)
    assert "asked to fail on 'boom'" in str(info.value)
    assert info.value.remote
    assert bus.call(ECHO, EchoRequest(text="after"), timeout=5).text == "after"
    assert echo.proc.poll() is None


def test_typed_error_keeps_its_class_and_detail(bus, echo):
    with pytest.raises(NotFound) as info:
        bus.call(ECHO, EchoRequest(text="ghost", fail="not_found"), timeout=5)
    assert info.value.detail == {"name": "ghost"}


def test_malformed_payload_names_the_field(bus, echo):
    wrong = Endpoint(ECHO.service, ECHO.verb, MistypedEcho, EchoReply)
    with pytest.raises(BadRequest) as info:
        bus.call(wrong, MistypedEcho(text=5), timeout=5)
    assert info.value.detail["path"] == "$.text"
    assert "Expected `str`, got `int`" in str(info.value)
    assert bus.call(ECHO, EchoRequest(text="still fine"), timeout=5).text == "still fine"


def test_garbage_bytes_get_a_decode_error(bus, echo):
    replies = list(bus.session.get(bus.instance_key(ECHO), payload=b"\xc1\xc1", attachment=b"0.1", timeout=5))
    assert len(replies) == 1
    from logos_shared.bus import decoder_for
    from logos_shared.messages.base import Error

    error = decoder_for(EchoReply | Error).decode(replies[0].ok.payload.to_bytes())
    assert isinstance(error, Error) and error.code == "bad_request"


def test_other_schema_version_is_refused(bus, echo):
    from logos_shared.bus import decoder_for, encode
    from logos_shared.messages.base import Error

    replies = list(bus.session.get(bus.instance_key(ECHO), payload=encode(EchoRequest(text="x")), attachment=b"9.9"))
    error = decoder_for(EchoReply | Error).decode(replies[0].ok.payload.to_bytes())
    assert error.code == "version_mismatch"
    with pytest.raises(VersionMismatch):
        from logos_shared.errors import raise_error

        raise_error(error)


def test_missing_service_is_named_not_timed_out(bus):
    """A call to nobody is `NoSuchService`, not a `Timeout` (how fast: scripts/bench/bus.py)."""
    with pytest.raises(NoSuchService) as info:
        bus.call(Endpoint("nobody", "echo", EchoRequest, EchoReply), EchoRequest(text="?"), timeout=60)
    assert "no such service: nobody" in str(info.value)
    assert info.value.detail == {"service": "nobody"}


def test_slow_handler_gives_a_typed_timeout(bus, echo):
    """The caller's timeout, not the handler's delay, ends the call (the overshoot: scripts/bench/bus.py)."""
    with pytest.raises(Timeout) as info:
        bus.call(ECHO, EchoRequest(text="slow", delay_s=2.0), timeout=0.5)
    assert info.value.detail == {"service": "echo", "timeout_s": "0.5"}
    assert bus.call(ECHO, EchoRequest(text="after the slow one"), timeout=5).text == "after the slow one"


def test_typed_events_cross_processes(bus, echo):
    received: list = []
    done = threading.Event()

    def on_event(event):
        received.append(event)
        if len(received) == 3:
            done.set()

    with bus.subscribe(ECHOED, on_event):
        wait_subscribed(bus.config, ECHOED)
        bus.call(ECHO, EchoRequest(text="tick", publish=3), timeout=5)
        assert done.wait(5)
    assert [(e.seq, e.text) for e in received] == [(0, "tick"), (1, "tick"), (2, "tick")]


def test_presence_follows_the_process(bus, echo):
    instances = bus.present("echo")
    assert len(instances) == 1 and instances[0][1].endswith(str(echo.proc.pid))
    echo.proc.kill()
    echo.proc.wait()
    wait_until(lambda: not bus.alive("echo"), 30, "the killed echo's presence gone")
    with pytest.raises(NoSuchService):
        bus.call(ECHO, EchoRequest(text="gone"), timeout=5)


@pytest.mark.parametrize("leave", ["stop", "kill"])
def test_calls_go_to_the_oldest_live_instance_and_on_when_it_leaves(bus, spawn, leave):
    """Each instance serves its own key and callers pick one from the live tokens, so a caller that used
    the first instance reaches the second as soon as the first is gone (stopped, or killed with -9)."""
    first = spawn(ECHO_NODE, "echo")
    assert bus.call(ECHO, EchoRequest(text="one"), timeout=5).served_by.endswith(str(first.proc.pid))
    second = spawn(ECHO_NODE, "echo")
    wait_until(lambda: len(bus.present("echo")) == 2, 60, "two echo instances present")
    for _ in range(3):
        assert bus.call(ECHO, EchoRequest(text="still one"), timeout=5).served_by.endswith(str(first.proc.pid))
    if leave == "stop":
        first.stop()
    else:
        first.proc.kill()
        first.proc.wait()
    for _ in range(3):
        assert bus.call(ECHO, EchoRequest(text="two"), timeout=5).served_by.endswith(str(second.proc.pid))
