"""The LOGOS bus: typed queryables, calls, pub/sub and presence over Zenoh.

Every handler replies: the typed result, or an `Error` when decoding fails, the handler raises, or
the caller speaks another schema version. Each bus is one instance: it serves a verb on the key of
its own instance, and a caller sends each request to one live instance of the service, picked from
the liveliness tokens (a Zenoh session may keep routing a shared key to a queryable that has left).
A call returns the typed reply or raises a `LogosError`: `NoSuchService` at once when no instance is
alive, `Timeout` when the reply is late, and the remote error's own class otherwise.
"""

from __future__ import annotations

import itertools
import json
import logging
import os
import socket
import threading
import time
from collections.abc import Callable
from pathlib import Path
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

import msgspec
import zenoh

from logos_shared import access, keys
from logos_shared.config import BusConfig
from logos_shared.errors import (
    InternalError,
    LogosError,
    NoReply,
    NoRouter,
    NoSuchService,
    Timeout,
    Unavailable,
    VersionMismatch,
    decode_failure,
    raise_error,
)
from logos_shared.messages.base import SCHEMA_VERSION, Endpoint, Error, Message, Topic

log = logging.getLogger("logos.bus")

ReqT = TypeVar("ReqT", bound=Message)
RepT = TypeVar("RepT", bound=Message)

_ENCODER = msgspec.msgpack.Encoder()
_VERSION = SCHEMA_VERSION.encode()
_decoders: dict[Any, msgspec.msgpack.Decoder] = {}
_decoders_lock = threading.Lock()
_buses_made = itertools.count()


def decoder_for(kind: Any) -> msgspec.msgpack.Decoder:
    """The msgpack decoder of a type, built once and shared."""
    dec = _decoders.get(kind)
    if dec is None:
        with _decoders_lock:
            dec = _decoders.setdefault(kind, msgspec.msgpack.Decoder(kind))
    return dec


def encode(message: Message) -> bytes:
    return _ENCODER.encode(message)


def zenoh_config(config: BusConfig, mode: str | None = None, role: str | None = None) -> zenoh.Config:
    """A Zenoh configuration with explicit endpoints, multicast scouting off, and authentication.

    A router listens on ``config.router_endpoint``, admits only the users in the credentials file and
    enforces the access control generated from the roles; a client or peer connects to it as `role`
    (``config.role`` by default). Without a credentials file a client connects anonymously, which an
    authenticating router refuses.
    """
    mode = mode or config.mode
    if mode not in ("router", "client", "peer"):
        raise ValueError(f"bus mode must be router, client or peer, not {mode!r}")
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false" if mode == "router" else "true")
    roles = access.load_roles(config.roles_file)
    if mode == "router":
        conf.insert_json5("listen/endpoints", json.dumps([config.router_endpoint]))
        if not config.credentials:
            raise ValueError("a LOGOS router needs a credentials file (bus.credentials)")
        access.ensure_credentials(Path(config.credentials), roles)
        conf.insert_json5("transport/auth/usrpwd", json.dumps({"dictionary_file": config.credentials}))
        conf.insert_json5("access_control", json.dumps(access.acl_config(roles)))
    else:
        conf.insert_json5("listen/endpoints", "[]")
        conf.insert_json5("connect/endpoints", json.dumps([config.router_endpoint]))
        if config.credentials:
            user = role or config.role
            password = access.ensure_credentials(Path(config.credentials), roles).get(user)
            if password is None:
                raise ValueError(f"no bus role named {user!r} (known: {', '.join(r.name for r in roles)})")
            conf.insert_json5("transport/auth/usrpwd", json.dumps({"user": user, "password": password}))
    return conf


class Server:
    """A queryable that decodes, dispatches to its handler on a worker pool, and always replies."""

    def __init__(self, bus: Bus, endpoint: Endpoint, handler: Callable[[Any], Message]) -> None:
        self.endpoint = endpoint
        self._handler = handler
        self._bus = bus
        self._key = keys.instance_key(endpoint.service, endpoint.verb, bus.instance)
        self._decoder = decoder_for(endpoint.request)
        self._queryable = bus.session.declare_queryable(self._key, self._on_query, complete=True)

    def _on_query(self, query: zenoh.Query) -> None:
        self._bus.executor.submit(self._answer, query)

    def _answer(self, query: zenoh.Query) -> None:
        try:
            reply = self._dispatch(query)
        except Exception:  # the last guard: a reply must still go out
            log.exception("reply construction failed on %s", self._key)
            reply = InternalError("reply construction failed").to_error()
        try:
            query.reply(self._key, encode(reply))
        except Exception:
            log.exception("could not send the reply on %s", self._key)
        finally:
            del query

    def _dispatch(self, query: zenoh.Query) -> Message:
        attachment = query.attachment
        peer_version = attachment.to_bytes() if attachment is not None else b""
        if peer_version != _VERSION:
            return VersionMismatch(
                f"{self.endpoint.service} speaks schema {SCHEMA_VERSION}, the caller "
                f"{peer_version.decode(errors='replace') or 'sent no version'}",
                expected=SCHEMA_VERSION,
            ).to_error()
        payload = query.payload
        try:
            request = self._decoder.decode(payload.to_bytes() if payload is not None else b"")
        except msgspec.DecodeError as exc:
            return decode_failure(exc).to_error()
        try:
            result = self._handler(request)
        except LogosError as exc:
            return exc.to_error()
        except Exception as exc:
            log.exception("handler of %s raised", self._key)
            return InternalError(f"{type(exc).__name__}: {exc}", service=self.endpoint.service).to_error()
        if not isinstance(result, (self.endpoint.reply, Error)):
            return InternalError(
                f"handler of {self._key} returned {type(result).__name__}, not {self.endpoint.reply!r}"
            ).to_error()
        return result

    def close(self) -> None:
        self._queryable.undeclare()

    def __enter__(self) -> Server:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Subscription:
    """A typed subscriber; events that fail to decode are logged and dropped."""

    def __init__(self, bus: Bus, topic: Topic, callback: Callable[[Any], None]) -> None:
        self.topic = topic
        self._callback = callback
        self._decoder = decoder_for(topic.event)
        self._subscriber = bus.session.declare_subscriber(keys.event_key(topic.name), self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            event = self._decoder.decode(sample.payload.to_bytes())
        except msgspec.DecodeError as exc:
            log.warning("dropped a malformed event on %s: %s", self.topic.name, exc)
            return
        try:
            self._callback(event)
        except Exception:
            log.exception("subscriber of %s raised", self.topic.name)

    def close(self) -> None:
        self._subscriber.undeclare()

    def __enter__(self) -> Subscription:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Directory:
    """The live instances of the services a bus calls, from their liveliness tokens.

    One liveliness subscriber keeps the table current; a liveliness query refreshes a service's
    instances the first time it is called and whenever the table would fail a call (no instance, or
    none that replied), so a missed token event costs a refresh, never a wrong answer. Instances stay
    in the order they appeared: callers use the oldest live one first.
    """

    def __init__(self, bus: Bus) -> None:
        self._bus = bus
        self._lock = threading.Lock()
        self._live: dict[str, dict[str, None]] = {}
        self._events = 0
        self._last_event: dict[tuple[str, str], int] = {}
        self._subscriber = bus.session.liveliness().declare_subscriber(keys.alive_pattern(), self._on_token)

    def instances(self, service: str) -> list[str]:
        """The live instances of `service`, oldest first."""
        with self._lock:
            live = self._live.get(service)
            if live is not None:
                return list(live)
        return self.refresh(service)

    def refresh(self, service: str) -> list[str]:
        """Ask the router for the live tokens of `service` and update the table with them, except
        for instances whose token events arrived meanwhile (those are newer than the answer)."""
        with self._lock:
            asked_at = self._events
        found = [instance for _, instance in self._bus.present(service)]
        with self._lock:
            live = self._live.setdefault(service, {})
            newer = {i for (s, i), at in self._last_event.items() if s == service and at > asked_at}
            for instance in list(live):
                if instance not in found and instance not in newer:
                    del live[instance]
            for instance in found:
                if instance not in newer:
                    live.setdefault(instance)
            return list(live)

    def _on_token(self, sample: zenoh.Sample) -> None:
        try:
            service, instance = keys.parse_alive_key(str(sample.key_expr))
        except ValueError:
            return
        with self._lock:
            self._events += 1
            self._last_event[(service, instance)] = self._events
            live = self._live.get(service)
            if live is None:
                return  # never called: its first call asks the router
            if sample.kind == zenoh.SampleKind.PUT:
                live.setdefault(instance)
            else:
                live.pop(instance, None)

    def close(self) -> None:
        self._subscriber.undeclare()


class Bus:
    """One Zenoh session with typed helpers. Use as a context manager or call `open`/`close`."""

    def __init__(self, config: BusConfig, *, mode: str | None = None, workers: int = 4,
                 role: str | None = None) -> None:
        self.config = config
        self.mode = mode or config.mode
        self.role = role or config.role
        made = next(_buses_made)
        self.instance = f"{socket.gethostname().replace('.', '-')}-{os.getpid()}" + (f"-{made}" if made else "")
        """This bus's instance name: the last chunk of the keys it serves and of its presence token."""
        self._workers = workers
        self._session: zenoh.Session | None = None
        self._directory: Directory | None = None
        self._executor: ThreadPoolExecutor | None = None
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._lock = threading.Lock()

    # lifecycle -----------------------------------------------------------------------------
    def open(self) -> Bus:
        try:
            self._session = zenoh.open(zenoh_config(self.config, self.mode, self.role))
        except zenoh.ZError as exc:
            reason = str(exc).split(" at /")[0]  # drop the library's source location
            hint = "" if self.mode == "router" else (
                f" (is LOGOS running? 'logos up' starts it; the router admits only the roles of this home's"
                f" credentials, and this process came as {self.role if self.config.credentials else 'nobody'})")
            raise Unavailable(
                f"cannot open a Zenoh {self.mode} session on {self.config.router_endpoint}: {reason}{hint}",
                endpoint=self.config.router_endpoint,
            ) from exc
        self._executor = ThreadPoolExecutor(self._workers, thread_name_prefix="logos-handler")
        return self

    def close(self) -> None:
        if self._session is None:
            return
        for publisher in self._publishers.values():
            publisher.undeclare()
        self._publishers.clear()
        if self._directory is not None:
            self._directory.close()
            self._directory = None
        self._session.close()
        self._session = None
        if self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)
            self._executor = None

    def __enter__(self) -> Bus:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def session(self) -> zenoh.Session:
        if self._session is None:
            raise RuntimeError("the bus is not open")
        return self._session

    @property
    def directory(self) -> Directory:
        """The live instances of the services this bus calls (made on first use)."""
        with self._lock:
            if self._directory is None:
                self._directory = Directory(self)
            return self._directory

    @property
    def executor(self) -> ThreadPoolExecutor:
        if self._executor is None:
            raise RuntimeError("the bus is not open")
        return self._executor

    # queries -------------------------------------------------------------------------------
    def serve(self, endpoint: Endpoint[ReqT, RepT], handler: Callable[[ReqT], RepT | Error]) -> Server:
        """Answer `endpoint` with `handler`; the handler may raise a `LogosError` to reply an error."""
        return Server(self, endpoint, handler)

    def call(self, endpoint: Endpoint[ReqT, RepT], request: ReqT, *, timeout: float | None = None) -> RepT:
        """Send `request` to a live instance of the service and return the typed reply, or raise the
        matching `LogosError`. An instance that gives no reply at once (it has just left) is passed
        over for the next live one."""
        timeout = self.config.call_timeout_s if timeout is None else timeout
        deadline = time.monotonic() + timeout
        payload = encode(request)
        tried: set[str] = set()
        for refresh in (False, True):
            if refresh and time.monotonic() >= deadline:
                break
            instances = (self.directory.refresh if refresh else self.directory.instances)(endpoint.service)
            for instance in instances:
                if instance in tried:
                    continue
                tried.add(instance)
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                replied, result = self._ask(endpoint, instance, payload, left, timeout)
                if replied:
                    return result
        self.check_router()
        if time.monotonic() >= deadline:
            raise Timeout(f"{endpoint.service}/{endpoint.verb} gave no reply within {timeout:g} s",
                          service=endpoint.service, timeout_s=timeout)
        if not self.directory.instances(endpoint.service):  # as the router said at the last refresh
            raise NoSuchService(f"no such service: {endpoint.service} is not running", service=endpoint.service)
        raise NoReply(f"{endpoint.service} is present but did not answer {endpoint.verb} (it failed, or the role "
                      f"{self.role} may not call it)", service=endpoint.service)

    def instance_key(self, endpoint: Endpoint, instance: str | None = None) -> str:
        """The key of `endpoint` at `instance`, or at the oldest live instance of its service
        (`NoSuchService` if none): for callers that send raw bytes."""
        if instance is None:
            live = self.directory.instances(endpoint.service) or self.directory.refresh(endpoint.service)
            if not live:
                raise NoSuchService(f"no such service: {endpoint.service} is not running", service=endpoint.service)
            instance = live[0]
        return keys.instance_key(endpoint.service, endpoint.verb, instance)

    def _ask(self, endpoint: Endpoint, instance: str, payload: bytes, left: float, timeout: float) -> tuple[bool, Any]:
        """Query one instance: (True, typed reply) or (False, None) when no reply came."""
        key = keys.instance_key(endpoint.service, endpoint.verb, instance)
        replies = self.session.get(key, payload=payload, attachment=_VERSION, timeout=left,
                                   consolidation=zenoh.ConsolidationMode.NONE)
        for reply in replies:
            ok = reply.ok
            if ok is None:
                text = reply.err.payload.to_string()
                if "timeout" in text.lower():
                    raise Timeout(f"{endpoint.service}/{endpoint.verb} gave no reply within {timeout:g} s",
                                  service=endpoint.service, timeout_s=timeout)
                raise InternalError(f"{endpoint.service}/{endpoint.verb} failed: {text}", service=endpoint.service)
            try:
                result = decoder_for(endpoint.reply | Error).decode(ok.payload.to_bytes())
            except msgspec.DecodeError as exc:
                raise InternalError(f"undecodable reply from {key}: {exc}", service=endpoint.service) from exc
            if isinstance(result, Error):
                raise_error(result)
            return True, result
        return False, None

    # pub/sub -------------------------------------------------------------------------------
    def publish(self, topic: Topic[ReqT], event: ReqT) -> None:
        publisher = self._publishers.get(topic.name)
        if publisher is None:
            publisher = self._declare_publisher(topic)
        publisher.put(_ENCODER.encode(event))

    def _declare_publisher(self, topic: Topic) -> zenoh.Publisher:
        with self._lock:
            publisher = self._publishers.get(topic.name)
            if publisher is None:
                # events carry progress and graph changes: block rather than drop when queues fill
                publisher = self.session.declare_publisher(
                    keys.event_key(topic.name), congestion_control=zenoh.CongestionControl.BLOCK
                )
                self._publishers[topic.name] = publisher
            return publisher

    def subscribe(self, topic: Topic[ReqT], callback: Callable[[ReqT], None]) -> Subscription:
        return Subscription(self, topic, callback)

    # presence ------------------------------------------------------------------------------
    def declare_presence(self, service: str) -> zenoh.LivelinessToken:
        """The liveliness token of this bus's instance of `service`: callers send it requests while
        it exists (declare it once the queryables are)."""
        return self.session.liveliness().declare_token(keys.alive_key(service, self.instance))

    def present(self, service: str | None = None, *, timeout: float = 1.0) -> list[tuple[str, str]]:
        """(service, instance) pairs whose liveliness tokens are alive now."""
        found = []
        for reply in self.session.liveliness().get(keys.alive_pattern(service), timeout=timeout):
            if reply.ok is not None:
                found.append(keys.parse_alive_key(str(reply.ok.key_expr)))
        return sorted(found)

    def alive(self, service: str, *, timeout: float = 1.0) -> bool:
        return bool(self.present(service, timeout=timeout))

    def check_router(self) -> None:
        """Raise `NoRouter` if this client or peer has lost its router (so nothing is blamed on a service)."""
        if self.mode != "router" and not list(self.session.info.routers_zid()):
            raise NoRouter(f"the Zenoh router at {self.config.router_endpoint} is unreachable (is LOGOS running? "
                           f"'logos up' restarts what stopped)", endpoint=self.config.router_endpoint)

    def wait_for(self, service: str, timeout: float) -> bool:
        """Wait until `service` is present; False if it did not appear in time."""
        deadline = time.monotonic() + timeout
        while True:
            if self.alive(service):
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.05)
