"""The bus admits only this home's roles, and each role only what the role table grants it.

Every attack here worked before the bus had authentication: a process answering the validator's
queries, forging "goal achieved", calling talos's execute or push, or serving hcg-store's keys.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import msgspec
import pytest

from logos_apollo.supervisor import start_router, stop_pid
from logos_shared.bus import Bus
from logos_shared.config import load_config
from logos_shared.errors import LogosError, NotFound, Unavailable
from logos_shared.messages import sophia, talos
from logos_shared.messages.base import health_endpoint
from logos_shared.world import Step

from conftest import HARNESS, TESTS, ServiceProcess, _wait_present, free_port, stop_process
from support.waiting import wait_until

ROGUE = TESTS / "support" / "rogue.py"
FORGED = "forged by a rogue process"


@pytest.fixture()
def network(config, monkeypatch):
    """A private router of the test home (its credentials), so no real service answers here."""
    monkeypatch.setenv("LOGOS_ZENOH_ENDPOINT", f"tcp/127.0.0.1:{free_port()}")
    private = load_config()
    comp = start_router(private, private.home_path / "logs" / "router-access.log")
    private_router[private.bus.router_endpoint] = comp
    yield private
    stop_pid(comp.pid, comp.marker)


private_router: dict = {}
"""The router process of each private network, by endpoint."""


class Rogue:
    """tests/support/rogue.py as its own process, with the given bus role."""

    def __init__(self, config, role: str, *args: str) -> None:
        env = dict(os.environ, LOGOS_BUS_ROLE=role, LOGOS_ZENOH_ENDPOINT=config.bus.router_endpoint)
        self.proc = subprocess.Popen([sys.executable, str(ROGUE), *args], env=env, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True)
        line = self.proc.stdout.readline()
        assert line.strip() == "ready", line + self.proc.stdout.read()

    def stop(self) -> None:
        stop_process(self.proc)


def _answered(bus: Bus, endpoint, request) -> object:
    """The reply or the typed error the call ends with."""
    try:
        return bus.call(endpoint, request, timeout=10)
    except LogosError as exc:
        return exc


def test_a_client_without_this_homes_credentials_gets_nothing(config, router, tmp_path):
    anonymous = msgspec.structs.replace(config.bus, credentials="")
    with pytest.raises(Unavailable, match="came as nobody"):
        Bus(anonymous).open()
    other_home = tmp_path / "users"
    other_home.write_text("operator:not-the-password\n")
    with pytest.raises(Unavailable):
        Bus(msgspec.structs.replace(config.bus, credentials=str(other_home))).open()
    users = Path(config.bus.credentials)
    assert oct(users.stat().st_mode & 0o777) == "0o600"
    assert oct(users.parent.stat().st_mode & 0o777) == "0o700"
    assert oct(config.home_path.stat().st_mode & 0o777) == "0o700"


@pytest.mark.parametrize("role,service,verb,allowed", [
    ("hermes", "validator", "validate_change", False),
    ("operator", "validator", "validate_change", False),
    ("validator", "validator", "validate_change", True),
    ("sophia", "hcg-store", "commit", False),
    ("operator", "hcg-store", "commit", False),
    ("hcg-store", "hcg-store", "commit", True),
    ("hermes", "talos", "execute", False),
    ("talos", "talos", "execute", True),
])
def test_only_a_service_answers_its_own_keys(network, role, service, verb, allowed):
    from logos_shared.messages import endpoints

    target = next(ep for ep in endpoints() if (ep.service, ep.verb) == (service, verb))
    rogue = Rogue(network, role, "serve", service, verb)
    try:
        with Bus(network.bus, role=HARNESS) as caller:
            # the rogue declared the target first, then its own health: once the health answers, the
            # router has seen both declarations
            wait_until(lambda: not isinstance(_answered(caller, health_endpoint(role), health_endpoint(role).request()),
                                              LogosError), 30, "the rogue's own health answering")
            outcome = _answered(caller, target, _sample_request(target))
    finally:
        rogue.stop()
    if allowed:
        assert isinstance(outcome, NotFound) and FORGED in str(outcome), outcome
    else:
        assert isinstance(outcome, Unavailable), outcome


def _sample_request(endpoint):
    from logos_shared.graph import GraphChange, Neighbourhood
    from logos_shared.messages import hcg_store, validator

    samples = {
        "validate_change": lambda: validator.ValidateChange(change=GraphChange(), neighbourhood=Neighbourhood()),
        "commit": lambda: hcg_store.Commit(change=GraphChange()),
        "execute": lambda: talos.Execute(step=Step(schema="Grasp", args=("red_block",))),
    }
    return samples[endpoint.verb]()


def test_only_sophia_publishes_progress(network):
    received: list[str] = []
    with Bus(network.bus) as operator, operator.subscribe(sophia.PROGRESS, lambda ev: received.append(ev.goal_id)):
        rogues = [Rogue(network, "hermes", "publish", "forged-by-hermes"),
                  Rogue(network, "operator", "publish", "forged-by-operator"),
                  Rogue(network, "sophia", "publish", "control")]
        try:
            # the forgers have been publishing all along
            wait_until(lambda: received.count("control") >= 50, 30, f"the control events arriving ({received[:5]})")
        finally:
            for rogue in rogues:
                rogue.stop()
    assert set(received) == {"control"}


@pytest.fixture()
def private_talos(network):
    proc = ServiceProcess(["-m", "logos_talos.node"], network.home_path / "logs" / "talos-access.log")
    env_endpoint = os.environ["LOGOS_ZENOH_ENDPOINT"]
    assert env_endpoint == network.bus.router_endpoint
    _wait_present(network, "talos", proc)
    yield network
    proc.stop()


def test_only_sophia_moves_the_robot_and_only_the_operator_pushes(private_talos):
    step = talos.Execute(step=Step(schema="NoSuchSkill", args=()))
    push = talos.Push(body="no_such_body", displacement=(0.01, 0.0))
    outcomes = {}
    for role in ("sophia", "operator", "hermes", "hcg-store", "dashboard"):
        with Bus(private_talos.bus, role=role) as bus:
            outcomes[role, "execute"] = _answered(bus, talos.EXECUTE, step)
            outcomes[role, "simulate"] = _answered(bus, talos.SIMULATE, talos.Simulate(steps=(step.step,)))
            outcomes[role, "push"] = _answered(bus, talos.PUSH, push)
    reached = {key for key, outcome in outcomes.items() if not isinstance(outcome, Unavailable)}
    assert reached == {("sophia", "execute"), ("sophia", "simulate"), ("operator", "push")}, outcomes


def test_a_dead_router_is_named_not_the_service(network):
    import signal

    from logos_shared.errors import NoRouter, NoSuchService

    with Bus(network.bus) as bus:
        with pytest.raises(NoSuchService):
            bus.call(sophia.GET_GOAL, sophia.GetGoal(goal_id="nobody-serves-this"))
        comp = private_router[network.bus.router_endpoint]
        os.kill(comp.pid, signal.SIGKILL)
        wait_until(lambda: not list(bus.session.info.routers_zid()), 30, "the session noticing the router gone")
        with pytest.raises(NoRouter, match="router"):
            bus.call(sophia.GET_GOAL, sophia.GetGoal(goal_id="nobody-serves-this"))


@pytest.mark.parametrize("victim", ["sophia", "router"])
def test_a_caller_following_a_goal_names_what_died(network, victim):
    """kill -9 of sophia or of the router while `logos goal` follows a goal: the follower raises at its
    next check, naming sophia or the router, instead of waiting out its timeout and blaming sophia."""
    import signal

    from logos_apollo.client import GoalFollower
    from logos_shared.domain import Goal
    from logos_shared.errors import NoRouter, NoSuchService
    from logos_shared.facts import Fact

    stand_in = ServiceProcess([str(TESTS / "support" / "stalled_sophia.py")],
                              network.home_path / "logs" / "stalled-sophia.log")
    try:
        _wait_present(network, "sophia", stand_in)
        with Bus(network.bus) as bus, GoalFollower(bus) as follower:
            follower.achieve(Goal(facts=(Fact("in", ("red_block", "target_bin")),)))
            pid = stand_in.proc.pid if victim == "sophia" else private_router[network.bus.router_endpoint].pid
            os.kill(pid, signal.SIGKILL)
            with pytest.raises(NoRouter if victim == "router" else NoSuchService) as info:
                for _ in follower.events(600):
                    pass
    finally:
        stand_in.stop()
    if victim == "router":
        assert "router" in str(info.value) and "sophia" not in str(info.value)
    else:
        assert info.value.detail == {"service": "sophia"} and not isinstance(info.value, NoRouter)
