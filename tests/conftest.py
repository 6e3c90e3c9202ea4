"""Fixtures that start the real stack pieces (Neo4j launcher, Zenoh router) in separate processes."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from logos_apollo.supervisor import Component, start_neo4j, start_router, stop_pid
from logos_shared.bus import Bus
from logos_shared.config import Config, load_config
from support.waiting import wait_until

TESTS = Path(__file__).resolve().parent


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def user_env(home: Path, **extra: str) -> dict[str, str]:
    """The environment of a user with their own home and private ports, as the demo tests run it."""
    env = dict(os.environ)
    for key in ("LOGOS_NEO4J_URI", "LOGOS_NEO4J_PASSWORD"):
        env.pop(key, None)
    env.update(LOGOS_HOME=str(home), LOGOS_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}",
               LOGOS_NEO4J_PORT=str(free_port()), LOGOS_NEO4J_HEAP="384m", LOGOS_UI_PORT=str(free_port()))
    env.update(extra)
    return env


@pytest.fixture(scope="session")
def stack_env(tmp_path_factory) -> dict[str, str]:
    """Environment for every process of the test stack: a private home and private ports."""
    home = tmp_path_factory.mktemp("logos-home")
    env = {
        "LOGOS_HOME": str(home),
        "LOGOS_ZENOH_ENDPOINT": f"tcp/127.0.0.1:{free_port()}",
        "LOGOS_NEO4J_PORT": str(free_port()),
        "LOGOS_UI_PORT": str(free_port()),
        "LOGOS_NEO4J_HEAP": "384m",
        # a shared 2-core machine can be slow; the suite tests behaviour, not speed
        "LOGOS_CALL_TIMEOUT": "30",
        # the bus roles of the test services, on top of LOGOS's own
        "LOGOS_BUS_ROLES": str(TESTS / "support" / "roles.toml"),
    }
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    yield env
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope="session")
def config(stack_env) -> Config:
    return load_config()


@pytest.fixture(scope="session")
def router(config) -> Component:
    comp = start_router(config, config.home_path / "logs" / "router.log")
    yield comp
    stop_pid(comp.pid, comp.marker)


@pytest.fixture(scope="session")
def neo4j_server(config) -> Component:
    comp = start_neo4j(config, config.home_path / "logs" / "neo4j.log")
    yield comp
    stop_pid(comp.pid, comp.marker)


HARNESS = "harness"
"""The bus role of the tests that drive a service directly (tests/support/roles.toml)."""


@pytest.fixture()
def bus(config, router) -> Bus:
    with Bus(config.bus, role=HARNESS) as b:
        yield b


class ServiceProcess:
    """A service started as its own OS process, stopped with SIGTERM at the end of the test."""

    def __init__(self, args: list[str], log: Path) -> None:
        self.log = log
        log.parent.mkdir(parents=True, exist_ok=True)
        self._out = open(log, "ab")
        self.proc = subprocess.Popen([sys.executable, *args], stdout=self._out, stderr=subprocess.STDOUT)

    def stop(self) -> int:
        stop_process(self.proc)
        self._out.close()
        return self.proc.returncode


def stop_process(proc: subprocess.Popen) -> None:
    """SIGTERM, then SIGKILL if it is still there after 20 s."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _wait_present(config, service: str, proc: "ServiceProcess", timeout: float = 90.0) -> None:
    with Bus(config.bus) as probe:
        wait_until(lambda: probe.alive(service), timeout, f"{service} present",
                   abort=lambda: proc.proc.poll() is not None and f"{service} exited:\n{proc.log.read_text()}")


@pytest.fixture(scope="session")
def hcg_services(config, router, neo4j_server):
    """validator and hcg-store as separate processes on the real Neo4j and Milvus Lite."""
    started = {}
    for service, module in (("validator", "logos_validator.node"), ("hcg-store", "logos_hcg_store.node")):
        proc = ServiceProcess(["-m", module], config.home_path / "logs" / f"{service}.log")
        started[service] = proc
        _wait_present(config, service, proc)
    yield started
    for proc in reversed(list(started.values())):
        proc.stop()


@pytest.fixture(scope="module")
def talos_proc(config, router):
    """talos as its own process: `logos ontology load` checks a domain against its skills."""
    proc = ServiceProcess(["-m", "logos_talos.node"], config.home_path / "logs" / "talos.log")
    _wait_present(config, "talos", proc, 90)
    yield proc
    assert proc.stop() == 0, proc.log.read_text()


MILVUS_PYTHON = TESTS.parent / ".venv-milvus" / "bin" / "python"


@pytest.fixture(scope="session")
def milvus_server(tmp_path_factory) -> str:
    """A Milvus standalone server (PyPI `milvus`, in .venv-milvus) on a private port; yields its URI."""
    if not MILVUS_PYTHON.exists():
        pytest.fail(f"{MILVUS_PYTHON} is missing: run scripts/setup")
    base = tmp_path_factory.mktemp("milvus-server")
    log = base / "wrapper.log"
    with open(log, "ab") as out:
        proc = subprocess.Popen([str(MILVUS_PYTHON), str(TESTS / "support" / "milvus_server.py"), str(base),
                                 str(free_port())], stdout=out, stderr=subprocess.STDOUT)
    try:
        ready = base / "ready"
        wait_until(ready.exists, 300, "the Milvus server ready",
                   abort=lambda: proc.poll() is not None and f"it exited:\n{log.read_text()}")
        yield ready.read_text().strip()
    finally:
        proc.terminate()
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture()
def lonely(config, monkeypatch):
    """A second, private Zenoh network (its own router, no services): to start one service alone on it.

    Yields ``start(module, service)`` which launches the service there and returns a Bus on that network.
    """
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    monkeypatch.setenv("LOGOS_ZENOH_ENDPOINT", endpoint)
    private = load_config()
    comp = start_router(private, private.home_path / "logs" / "router-lonely.log")
    started: list[ServiceProcess] = []
    buses: list[Bus] = []

    def start(module: str, service: str) -> Bus:
        proc = ServiceProcess(["-m", module], private.home_path / "logs" / f"{service}-lonely.log")
        started.append(proc)
        _wait_present(private, service, proc)
        bus = Bus(private.bus, role=HARNESS).open()
        buses.append(bus)
        return bus

    yield start
    for bus in buses:
        bus.close()
    for proc in started:
        proc.stop()
    stop_pid(comp.pid, comp.marker)


@pytest.fixture()
def spawn(config, router):
    """Start service processes (``spawn(args, service_name)``), waiting until each is present."""
    started: list[ServiceProcess] = []

    def _spawn(args: list[str], service: str, timeout: float = 60.0) -> ServiceProcess:
        proc = ServiceProcess(args, config.home_path / "logs" / f"{service}-{len(started)}.log")
        started.append(proc)
        _wait_present(config, service, proc, timeout)
        return proc

    yield _spawn
    for proc in reversed(started):
        proc.stop()
