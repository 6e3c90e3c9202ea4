"""The base of every LOGOS message, the typed `Error` reply, and the messages all services share."""

from __future__ import annotations

import enum
from typing import Annotated, Generic, TypeVar

import msgspec

SCHEMA_VERSION = "0.1"
"""Version of the message schemas; a peer with another major.minor is told so in a typed error."""

Name = Annotated[str, msgspec.Meta(min_length=1, max_length=200, pattern=r"^[A-Za-z0-9_.:\-?]+$")]
"""An entity, schema or predicate name."""


class Message(msgspec.Struct, frozen=True, kw_only=True, tag_field="type", forbid_unknown_fields=True):
    """Base of every request, reply and event: tagged by class name, unknown fields rejected."""


class ErrorCode(str, enum.Enum):
    """Why a request failed. Callers raise the exception class registered for the code."""

    BAD_REQUEST = "bad_request"
    """The payload could not be decoded or fails a constraint; ``detail['path']`` names the field."""
    VERSION_MISMATCH = "version_mismatch"
    NOT_FOUND = "not_found"
    INVALID_CHANGE = "invalid_change"
    UNAVAILABLE = "unavailable"
    """A service this one depends on is down or unreachable."""
    TIMEOUT = "timeout"
    INTERNAL = "internal"
    """The handler raised; the server keeps serving."""


class Error(Message, tag="error"):
    """A typed failure reply: what went wrong (code), a one-line message, and structured detail."""

    code: ErrorCode
    message: str
    detail: dict[str, str] = {}


class HealthRequest(Message, tag="health_request"):
    """Ask a service whether it is alive and which version it runs."""


class HealthReply(Message, tag="health_reply"):
    service: str
    instance: str
    version: str
    uptime_s: float
    schema_version: str = SCHEMA_VERSION
    ready: bool = True
    detail: dict[str, str] = {}


ReqT = TypeVar("ReqT", bound=Message)
RepT = TypeVar("RepT", bound=Message)


class Endpoint(Generic[ReqT, RepT]):
    """A queryable: which service answers it, under which verb, with which request and reply types."""

    __slots__ = ("service", "verb", "request", "reply")

    def __init__(self, service: str, verb: str, request: type[ReqT], reply: type[RepT]) -> None:
        self.service = service
        self.verb = verb
        self.request = request
        self.reply = reply

    def __repr__(self) -> str:
        return f"Endpoint({self.service}/{self.verb})"


class Topic(Generic[ReqT]):
    """A pub/sub topic and the event type (or tagged union of event types) it carries."""

    __slots__ = ("name", "event")

    def __init__(self, name: str, event: type[ReqT]) -> None:
        self.name = name
        self.event = event

    def __repr__(self) -> str:
        return f"Topic({self.name})"


def health_endpoint(service: str) -> Endpoint[HealthRequest, HealthReply]:
    """The health queryable every service serves."""
    return Endpoint(service, "health", HealthRequest, HealthReply)
