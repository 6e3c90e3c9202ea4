"""Validation in worker processes, each request bounded in time and memory.

pyshacl cannot be interrupted from another thread, so every validation runs in a worker process
(``python -m logos_validator.workers``, talking over two pipes). The parent waits for the
reply while it watches the worker's resident memory; a worker past the time or the memory bound is
killed at once and replaced, and the request is refused with a `BadRequest` naming the bound. A
large change therefore never keeps the validator busy past its bound, and other requests go to the
other workers meanwhile.
"""

from __future__ import annotations

import logging
import os
import queue
import subprocess
import sys
import threading
import time
from multiprocessing.connection import Connection

import msgspec

from logos_shared.config import ValidatorConfig
from logos_shared.errors import BadRequest, InternalError, LogosError, Unavailable, raise_error
from logos_shared.graph import ValidationReport
from logos_shared.messages import validator as msg
from logos_shared.messages.base import Error

log = logging.getLogger("logos.validator.workers")

_REQUESTS = msgspec.msgpack.Decoder(msg.ValidateChange | msg.ValidatePlan)
_REPLIES = msgspec.msgpack.Decoder(msg.Validation | Error)
_ENCODER = msgspec.msgpack.Encoder()
_POLL_S = 0.05
_START_TIMEOUT_S = 300.0


def _work(requests: Connection, replies: Connection, memory_limit_mb: int) -> None:
    """A worker's whole life: build the validator, say ready, answer requests until the pipe closes."""
    from logos_shared.ontology import default_domain_path
    from logos_validator.engine import ShapeValidator

    shapes = ShapeValidator()
    shapes.validate_domain(default_domain_path())  # compiles the shapes' SPARQL before the first request
    replies.send_bytes(b"ready")
    while True:
        try:
            data = requests.recv_bytes()
        except EOFError:
            return
        try:
            request = _REQUESTS.decode(data)
            if isinstance(request, msg.ValidateChange):
                report = shapes.validate(request.change, request.neighbourhood)
            else:
                report = shapes.validate_plan(request.nodes, request.rels, request.context)
            reply: msgspec.Struct = msg.Validation(report=report)
        except LogosError as exc:
            reply = exc.to_error()
        except MemoryError:
            reply = _memory_error(memory_limit_mb).to_error()
        except Exception as exc:  # the parent must get an answer
            reply = InternalError(f"{type(exc).__name__}: {exc}", service=msg.SERVICE).to_error()
        replies.send_bytes(_ENCODER.encode(reply))


def _memory_error(limit_mb: int) -> BadRequest:
    return BadRequest(f"validation stopped: checking this change needs more than {limit_mb} MB "
                      f"(validator.memory_limit_mb); split the change", limit="validator.memory_limit_mb",
                      max=limit_mb)


def _rss_mb(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


class _Worker:
    """One worker process and the two ends of its pipes."""

    def __init__(self, memory_limit_mb: int) -> None:
        their_requests, our_requests = os.pipe()
        our_replies, their_replies = os.pipe()
        self.process = subprocess.Popen(
            [sys.executable, "-m", "logos_validator.workers", str(their_requests), str(their_replies),
             str(memory_limit_mb)], pass_fds=(their_requests, their_replies), stdin=subprocess.DEVNULL)
        os.close(their_requests)
        os.close(their_replies)
        self.requests = Connection(our_requests, readable=False)
        self.replies = Connection(our_replies, writable=False)

    @property
    def pid(self) -> int:
        return self.process.pid

    def wait_ready(self, timeout: float) -> None:
        try:
            ready = self.replies.poll(timeout) and self.replies.recv_bytes() == b"ready"
        except (EOFError, OSError):
            ready = False
        if not ready:
            self.kill()
            raise Unavailable(f"a validation worker did not start within {timeout:g} s")

    def kill(self) -> None:
        self.process.kill()
        self.process.wait()
        self.requests.close()
        self.replies.close()


class WorkerPool:
    """`config.workers` validation processes; `validate` runs one request under the bounds."""

    def __init__(self, config: ValidatorConfig) -> None:
        self.config = config
        self._idle: queue.Queue[_Worker] = queue.Queue()
        self._lock = threading.Lock()
        self._workers: set[_Worker] = set()
        self._closed = False
        self.stopped_past_bounds = 0
        """How many requests were stopped at a bound (their worker killed)."""
        started = [self._spawn() for _ in range(config.workers)]
        for worker in started:
            worker.wait_ready(_START_TIMEOUT_S)
            self._idle.put(worker)

    def _spawn(self) -> _Worker:
        worker = _Worker(self.config.memory_limit_mb)
        with self._lock:
            self._workers.add(worker)
        return worker

    def _replace(self, worker: _Worker) -> None:
        """Kill `worker` and start another in the background."""
        worker.kill()
        with self._lock:
            self._workers.discard(worker)
            if self._closed:
                return

        def start() -> None:
            fresh = self._spawn()
            try:
                fresh.wait_ready(_START_TIMEOUT_S)
            except Unavailable:
                with self._lock:
                    self._workers.discard(fresh)
                    if not self._closed:
                        log.exception("a replacement validation worker failed to start")
                return
            self._idle.put(fresh)

        threading.Thread(target=start, name="logos-validation-respawn", daemon=True).start()

    def validate(self, request: msg.ValidateChange | msg.ValidatePlan) -> ValidationReport:
        """The report of one request, or a `BadRequest` naming the bound it went past."""
        limit_s, limit_mb = self.config.time_limit_s, self.config.memory_limit_mb
        deadline = time.monotonic() + limit_s
        try:
            worker = self._idle.get(timeout=limit_s)
        except queue.Empty:
            raise Unavailable(f"every validation worker stayed busy for {limit_s:g} s "
                              f"(validator.workers = {self.config.workers})", limit="validator.workers") from None
        try:
            worker.requests.send_bytes(_ENCODER.encode(request))
            while not worker.replies.poll(_POLL_S):
                if worker.process.poll() is not None:
                    raise EOFError(f"exit status {worker.process.returncode}")
                if _rss_mb(worker.pid) > limit_mb:
                    self.stopped_past_bounds += 1
                    self._replace(worker)
                    raise _memory_error(limit_mb)
                if time.monotonic() >= deadline:
                    self.stopped_past_bounds += 1
                    self._replace(worker)
                    raise BadRequest(f"validation stopped after {limit_s:g} s (validator.time_limit_s): the "
                                     f"change is too large to check in time; split it",
                                     limit="validator.time_limit_s", max=limit_s)
            reply = _REPLIES.decode(worker.replies.recv_bytes())
        except (EOFError, OSError) as exc:
            self._replace(worker)
            raise InternalError(f"a validation worker died while checking the change ({exc or 'no reply'})",
                                service=msg.SERVICE) from exc
        self._idle.put(worker)
        if isinstance(reply, Error):
            raise_error(reply)
        return reply.report

    def worker_pids(self) -> list[int]:
        with self._lock:
            return sorted(w.pid for w in self._workers)

    def idle(self) -> int:
        return self._idle.qsize()

    def close(self) -> None:
        with self._lock:
            self._closed = True
            workers = list(self._workers)
            self._workers.clear()
        for worker in workers:
            worker.kill()


if __name__ == "__main__":
    _work(Connection(int(sys.argv[1]), writable=False), Connection(int(sys.argv[2]), readable=False), int(sys.argv[3]))
