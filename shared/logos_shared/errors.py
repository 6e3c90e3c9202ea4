"""Typed exceptions, one per `ErrorCode`, used on both sides of the bus.

A handler raises e.g. `NotFound`; the server replies ``Error(code=not_found)``; the caller raises
`NotFound` again with the same message and detail. Exceptions that are not `LogosError` become
``internal`` errors at the server.
"""

from __future__ import annotations

import re

import msgspec

from logos_shared.messages.base import Error, ErrorCode


class LogosError(Exception):
    """Base of every typed LOGOS failure; ``detail`` carries structured context."""

    code: ErrorCode = ErrorCode.INTERNAL

    def __init__(self, message: str, **detail: object) -> None:
        super().__init__(message)
        self.message = message
        self.detail = {k: str(v) for k, v in detail.items()}
        self.remote = False

    def to_error(self) -> Error:
        return Error(code=self.code, message=self.message, detail=self.detail)


class BadRequest(LogosError):
    code = ErrorCode.BAD_REQUEST


class VersionMismatch(LogosError):
    code = ErrorCode.VERSION_MISMATCH


class NotFound(LogosError):
    code = ErrorCode.NOT_FOUND


class InvalidChange(LogosError):
    code = ErrorCode.INVALID_CHANGE


class Unavailable(LogosError):
    code = ErrorCode.UNAVAILABLE


class NoSuchService(Unavailable):
    """Nobody serves the key: the service is not running."""


class NoRouter(Unavailable):
    """The Zenoh router is unreachable: nothing on the bus can be reached."""


class NoReply(Unavailable):
    """The service is present but no reply came (it crashed or dropped the query)."""


class Timeout(LogosError):
    code = ErrorCode.TIMEOUT


class InternalError(LogosError):
    code = ErrorCode.INTERNAL


_BY_CODE: dict[ErrorCode, type[LogosError]] = {
    cls.code: cls
    for cls in (BadRequest, VersionMismatch, NotFound, InvalidChange, Unavailable, Timeout, InternalError)
}

_FIELD_PATH = re.compile(r"at `(\$[^`]*)`")


def raise_error(error: Error) -> None:
    """Raise the exception class that matches a received `Error` reply."""
    exc = _BY_CODE.get(error.code, InternalError)(error.message, **error.detail)
    exc.remote = True
    raise exc


def decode_failure(exc: msgspec.DecodeError) -> BadRequest:
    """A `BadRequest` for a payload that failed to decode, naming the failing field when known."""
    text = str(exc)
    match = _FIELD_PATH.search(text)
    detail = {"path": match.group(1)} if match else {}
    return BadRequest(f"malformed request: {text}", **detail)
