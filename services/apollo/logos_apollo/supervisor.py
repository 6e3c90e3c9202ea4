"""Starts, watches and stops the processes of a single-machine LOGOS deployment.

Order: Neo4j (the launcher in deploy/neo4j, unless an external URI is configured), the Zenoh router,
then every installed service. Each process is detached into its own session, logs into one run
folder, and is recorded in ``<home>/runs/current/state.json`` so that `status` and `down` work from
any later command.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import msgspec

from logos_shared.bus import Bus
from logos_shared.config import Config
from logos_shared.errors import LogosError
from logos_shared.messages.base import HealthReply, health_endpoint
from logos_shared.topology import ROUTER_MODULE, ServiceSpec, installed_services

NEO4J_START_TIMEOUT_S = 300.0
ROUTER_START_TIMEOUT_S = 15.0
SERVICE_START_TIMEOUT_S = 120.0
STOP_TIMEOUT_S = 30.0


class StartupError(LogosError):
    """A component did not come up; the message names it and quotes the end of its log."""


class Component(msgspec.Struct):
    """A process the supervisor started."""

    name: str
    kind: str  # "neo4j" | "router" | "service"
    pid: int
    log: str
    marker: str
    """A string in the process's command line, so a recycled pid is not mistaken for it."""
    stopped: bool = False
    """Set by `down`: the process was stopped on purpose, not crashed."""


class RunState(msgspec.Struct):
    run_dir: str
    started_at: str
    components: list[Component] = []


class ComponentStatus(msgspec.Struct):
    name: str
    kind: str
    state: str  # "running" | "crashed" | "stopped" | "external"
    pid: int | None = None
    version: str = ""
    instance: str = ""
    detail: str = ""


def repo_root() -> Path:
    return Path(__file__).resolve().parents[3]


def launcher_jar() -> Path:
    """The built Neo4j launcher (``scripts/setup`` builds it); ``$LOGOS_NEO4J_LAUNCHER`` overrides."""
    env = os.environ.get("LOGOS_NEO4J_LAUNCHER")
    return Path(env) if env else repo_root() / "deploy" / "neo4j" / "target" / "logos-neo4j-launcher.jar"


def log_tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return "(no log)"


def _child_env(config: Config) -> dict[str, str]:
    env = dict(os.environ)
    env["LOGOS_HOME"] = config.home
    env.setdefault("MUJOCO_GL", "egl")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return env


def _spawn(cmd: list[str], log_path: Path, env: dict[str, str]) -> subprocess.Popen:
    log_path.parent.mkdir(parents=True, exist_ok=True)
    with open(log_path, "ab") as out:
        return subprocess.Popen(
            cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env, start_new_session=True
        )


def is_running(pid: int, marker: str) -> bool:
    """True if `pid` is alive and is still the process that was started (not a recycled pid)."""
    try:
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        status = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()
    except OSError:
        return False
    return marker in cmdline and status[0] != "Z"


def stop_pid(pid: int, marker: str, timeout: float = STOP_TIMEOUT_S) -> bool:
    """SIGTERM, then SIGKILL after `timeout`; True if the process stopped on SIGTERM."""
    if not is_running(pid, marker):
        return True
    os.kill(pid, signal.SIGTERM)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        _reap(pid)
        if not is_running(pid, marker):
            return True
        time.sleep(0.1)
    os.kill(pid, signal.SIGKILL)
    _reap(pid)
    return False


def _reap(pid: int) -> None:
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        pass


def _tcp_open(endpoint: str) -> bool:
    host, _, port = endpoint.split("/", 1)[-1].rpartition(":")
    try:
        with socket.create_connection((host, int(port)), timeout=0.5):
            return True
    except OSError:
        return False


# single components (the test suite starts Neo4j and the router through these too) ----------
def start_neo4j(config: Config, log_path: Path) -> Component:
    """Start the Neo4j launcher and wait until its ready marker appears."""
    jar = launcher_jar()
    if not jar.exists():
        raise StartupError(f"the Neo4j launcher is not built ({jar} is missing): run scripts/setup")
    data = config.neo4j_data
    data.mkdir(parents=True, exist_ok=True)
    ready = data / "ready"
    ready.unlink(missing_ok=True)
    cmd = [
        os.environ.get("LOGOS_JAVA", "java"), f"-Xms{config.neo4j.heap}", f"-Xmx{config.neo4j.heap}",
        "-XX:+UseSerialGC", "--add-opens=java.base/java.nio=ALL-UNNAMED", "--add-opens=java.base/sun.nio.ch=ALL-UNNAMED",
        "-jar", str(jar),
        "--data-dir", str(data), "--host", config.neo4j.host, "--port", str(config.neo4j.port),
        "--auth", "on" if config.neo4j.auth else "off",
    ]
    if _tcp_open(f"tcp/{config.neo4j.host}:{config.neo4j.port}"):
        raise StartupError(f"port {config.neo4j.port} is already in use: is another Neo4j running?")
    proc = _spawn(cmd, log_path, _child_env(config))
    deadline = time.monotonic() + NEO4J_START_TIMEOUT_S
    while not ready.exists():
        if proc.poll() is not None:
            raise StartupError(f"neo4j exited with code {proc.returncode}:\n{log_tail(log_path)}")
        if time.monotonic() > deadline:
            stop_pid(proc.pid, str(jar))
            raise StartupError(f"neo4j was not ready after {NEO4J_START_TIMEOUT_S:g} s:\n{log_tail(log_path)}")
        time.sleep(0.2)
    return Component("neo4j", "neo4j", proc.pid, str(log_path), str(jar))


def start_router(config: Config, log_path: Path) -> Component:
    """Start the Zenoh router process and wait until its endpoint accepts connections."""
    if _tcp_open(config.bus.router_endpoint):
        raise StartupError(f"{config.bus.router_endpoint} is already in use: is another router running?")
    proc = _spawn([sys.executable, "-m", ROUTER_MODULE], log_path, _child_env(config))
    deadline = time.monotonic() + ROUTER_START_TIMEOUT_S
    while not _tcp_open(config.bus.router_endpoint):
        if proc.poll() is not None:
            raise StartupError(f"the router exited with code {proc.returncode}:\n{log_tail(log_path)}")
        if time.monotonic() > deadline:
            stop_pid(proc.pid, ROUTER_MODULE)
            raise StartupError(f"the router did not listen within {ROUTER_START_TIMEOUT_S:g} s")
        time.sleep(0.05)
    return Component("router", "router", proc.pid, str(log_path), ROUTER_MODULE)


def start_service(config: Config, spec: ServiceSpec, log_path: Path, bus: Bus) -> Component:
    """Start a service process and wait until its presence token appears."""
    proc = _spawn([sys.executable, "-m", spec.module], log_path, _child_env(config))
    deadline = time.monotonic() + SERVICE_START_TIMEOUT_S
    while not bus.alive(spec.name):
        if proc.poll() is not None:
            raise StartupError(f"{spec.name} exited with code {proc.returncode}:\n{log_tail(log_path)}")
        if time.monotonic() > deadline:
            stop_pid(proc.pid, spec.module)
            raise StartupError(f"{spec.name} was not present after {SERVICE_START_TIMEOUT_S:g} s")
        time.sleep(0.1)
    return Component(spec.name, "service", proc.pid, str(log_path), spec.module)


class Supervisor:
    """`up`, `status` and `down` of the whole deployment described by a configuration."""

    def __init__(self, config: Config) -> None:
        self.config = config
        self.runs = config.home_path / "runs"
        self.current = self.runs / "current"

    def load_state(self) -> RunState | None:
        path = self.current / "state.json"
        if not path.exists():
            return None
        return msgspec.json.decode(path.read_bytes(), type=RunState)

    def _save(self, state: RunState) -> None:
        path = Path(state.run_dir) / "state.json"
        tmp = path.with_suffix(".tmp")
        tmp.write_bytes(msgspec.json.format(msgspec.json.encode(state)))
        tmp.replace(path)

    def running_components(self) -> list[Component]:
        state = self.load_state()
        return [c for c in state.components if is_running(c.pid, c.marker)] if state else []

    def up(self, progress=lambda component: None) -> RunState:
        """Start what is not running yet: everything, or, after a crash, what crashed (a restarted
        router brings every service back with it). On a failure stop what this call started and raise."""
        state = self.load_state()
        if state is not None and any(not c.stopped for c in self.running_components()):
            return self._restart_crashed(state, progress)
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S")
        run_dir = self.runs / stamp
        run_dir.mkdir(parents=True, exist_ok=True)
        if self.current.is_symlink() or self.current.exists():
            self.current.unlink()
        self.current.symlink_to(run_dir.name)
        state = RunState(str(run_dir), datetime.now(timezone.utc).isoformat())
        try:
            if self.config.neo4j_embedded:
                self._add(state, start_neo4j(self.config, run_dir / "neo4j.log"), progress)
            self._add(state, start_router(self.config, run_dir / "router.log"), progress)
            with Bus(self.config.bus) as bus:
                for spec in installed_services():
                    self._add(state, start_service(self.config, spec, run_dir / f"{spec.name}.log", bus), progress)
        except BaseException:
            self.down()
            raise
        return state

    def _restart_crashed(self, state: RunState, progress) -> RunState:
        crashed = [c for c in state.components if not c.stopped and not is_running(c.pid, c.marker)]
        if not crashed:
            return state
        run_dir = Path(state.run_dir)
        names = {c.name for c in crashed}
        if "router" in names:  # the services' sessions and tokens went with it
            for comp in state.components:
                if comp.kind == "service" and comp.name not in names:
                    stop_pid(comp.pid, comp.marker)
                    names.add(comp.name)
        order = [c.name for c in state.components]
        started = {"neo4j": lambda: start_neo4j(self.config, run_dir / "neo4j.log"),
                   "router": lambda: start_router(self.config, run_dir / "router.log")}
        for name in order:
            if name not in names or name not in started:
                continue
            self._replace(state, started[name](), progress)
        services = [s for s in installed_services() if s.name in names]
        if services:
            with Bus(self.config.bus) as bus:
                for spec in services:
                    self._replace(state, start_service(self.config, spec, run_dir / f"{spec.name}.log", bus), progress)
        return state

    def _replace(self, state: RunState, component: Component, progress) -> None:
        state.components = [component if c.name == component.name else c for c in state.components]
        self._save(state)
        progress(component)

    def _add(self, state: RunState, component: Component, progress) -> None:
        state.components.append(component)
        self._save(state)
        progress(component)

    def restart_service(self, spec: ServiceSpec, bus: Bus) -> Component:
        """Start a recorded service again (after it stopped or crashed), appending to its log."""
        state = self.load_state()
        if state is None:
            raise StartupError("LOGOS is not running: use 'logos up'")
        old = next((c for c in state.components if c.name == spec.name), None)
        if old is not None and is_running(old.pid, old.marker):
            return old
        log = Path(old.log) if old else Path(state.run_dir) / f"{spec.name}.log"
        comp = start_service(self.config, spec, log, bus)
        state.components = [c for c in state.components if c.name != spec.name] + [comp]
        self._save(state)
        return comp

    def status(self) -> list[ComponentStatus]:
        """Every recorded component: running (with version, from its health reply) or crashed."""
        state = self.load_state()
        out: list[ComponentStatus] = []
        if not self.config.neo4j_embedded:
            out.append(ComponentStatus("neo4j", "neo4j", "external", detail=self.config.neo4j_uri))
        if state is None:
            return out
        bus = None
        try:
            for comp in state.components:
                alive = is_running(comp.pid, comp.marker)
                status = ComponentStatus(comp.name, comp.kind, "running" if alive else "crashed", comp.pid)
                if comp.stopped and not alive:
                    status.state = "stopped"
                elif not alive:
                    status.detail = f"process {comp.pid} is gone; log {comp.log}:\n{log_tail(Path(comp.log), 5)}"
                elif comp.kind == "service":
                    if bus is None:
                        bus = Bus(self.config.bus).open()
                    self._fill_health(bus, comp, status)
                out.append(status)
        finally:
            if bus is not None:
                bus.close()
        return out

    def _fill_health(self, bus: Bus, comp: Component, status: ComponentStatus) -> None:
        try:
            health: HealthReply = bus.call(health_endpoint(comp.name), health_endpoint(comp.name).request(), timeout=3)
        except LogosError as exc:
            status.state = "unresponsive"
            status.detail = str(exc)
            return
        status.version = health.version
        status.instance = health.instance
        status.detail = ", ".join(f"{k}={v}" for k, v in health.detail.items())

    def down(self) -> list[tuple[str, bool]]:
        """Stop every recorded component in reverse start order; (name, stopped cleanly) pairs."""
        state = self.load_state()
        if state is None:
            return []
        results = []
        for comp in reversed(state.components):
            if comp.stopped:
                continue
            results.append((comp.name, stop_pid(comp.pid, comp.marker)))
            comp.stopped = True
            self._save(state)
        return results
