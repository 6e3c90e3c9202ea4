"""Requests, replies and events of talos, the service that owns the simulated physical world.

The world's own data types (`SceneSpec`, `Step`, `ObservedState`, `StepOutcome`, `RolloutResult`, the
typed step failures) live in `logos_shared.world`; here they travel as fields of tagged messages.
A step that cannot run (unknown schema, unknown entity, wrong argument types, ...) is not a bus
error: it comes back as a failed `StepOutcome` with a typed ``failure``. Bus errors are for requests
that cannot be decoded (``BadRequest`` naming the field), a push on a body that is not a block
(``NotFound``) and a scene that hcg-store cannot provide (``Unavailable``, ``BadRequest``).
"""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from logos_shared.domain import DomainModel
from logos_shared.graph import NodeRecord, RelRecord
from logos_shared.messages.base import Endpoint, Message, Topic, health_endpoint
from logos_shared.records import EntityView
from logos_shared.world import BodyPose, ObservedState, RolloutResult, SceneSpec, Step, StepOutcome

SERVICE = "talos"

Seconds = Annotated[float, msgspec.Meta(gt=0, le=60)]
Newtons = Annotated[float, msgspec.Meta(gt=0, le=50)]
Metres = Annotated[float, msgspec.Meta(ge=-2, le=2)]
"""A displacement on the table: finite and within reach of any scene."""
Force = Annotated[float, msgspec.Meta(ge=-50, le=50)]


# acting ----------------------------------------------------------------------------------------
class Execute(Message, tag="execute"):
    """Run one grounded step on the real (simulated) world."""

    step: Step
    motion: bool = False
    """Return the step's motion (`Motion`: frames at talos's frame rate), for a recording."""


class Executed(Message, tag="executed"):
    outcome: StepOutcome


class Simulate(Message, tag="simulate"):
    """Rehearse steps on a copy of the current world; the world itself is not touched.

    The rollout stops at the first failed step. ``rollout_id`` names it in recordings and events;
    talos picks one when it is empty.
    """

    steps: tuple[Step, ...]
    rollout_id: str = ""
    motion: bool = False
    """Return each step's motion (`Motion`: frames at talos's frame rate), for a recording."""


class Simulated(Message, tag="simulated"):
    result: RolloutResult


# observing and setting up ----------------------------------------------------------------------
class Observe(Message, tag="observe"):
    """The current state of the world: poses, contacts and the facts derived from geometry."""


class Reset(Message, tag="reset"):
    """Put the current scene back in its initial state."""


class LoadScene(Message, tag="load_scene"):
    """Build the world from ``scene``, or from hcg-store's entities when ``from_hcg`` is true.

    Give exactly one of the two. The world starts in the scene's initial state.
    """

    scene: SceneSpec | None = None
    from_hcg: bool = False


class Observation(Message, tag="observation"):
    """The world's state; after `LoadScene` also the scene built and the entities it left out."""

    state: ObservedState
    scene: SceneSpec | None = None
    #: one line per graph entity that was not put in the scene, saying why (``LoadScene(from_hcg)``).
    ignored: tuple[str, ...] = ()
    #: after `LoadScene`: the scene's bodies as the graph's entities (no uuids), for the HCG to hold.
    entities: tuple[EntityView, ...] = ()


class Push(Message, tag="push"):
    """An external disturbance of a block (the "surprise" scenario), applied through physics.

    Give exactly one of ``displacement`` (drive the block by dx, dy metres along its support, with a
    force of at most ``max_force``) or ``force`` (a constant force in newtons, world frame, for
    ``duration_s``). The world then settles for ``settle_s`` before the observation is taken.
    """

    body: str
    displacement: tuple[Metres, Metres] | None = None
    force: tuple[Force, Force, Force] | None = None
    duration_s: Seconds = 0.3
    max_force: Newtons = 3.0
    settle_s: Seconds = 1.0


# domains ---------------------------------------------------------------------------------------
class CheckDomain(Message, tag="check_domain"):
    """Compare a domain model with talos's skills for it, before the domain is loaded anywhere.

    ``domain`` names the skill module (``logos_talos.skills.<domain>``); ``source`` names where the
    model was read from (the domain folder), for the messages.
    """

    domain: str
    model: DomainModel
    source: str = ""
    #: the domain's default scene as records (its Entity nodes and IS_A links), checked for bodies in
    #: one place and bodies out of reach; ``scene_source`` names its file.
    scene_nodes: tuple[NodeRecord, ...] = ()
    scene_rels: tuple[RelRecord, ...] = ()
    scene_source: str = ""


class DomainChecked(Message, tag="domain_checked"):
    """``problems``: one line per mismatch, naming both sides (empty: consistent)."""

    domain: str
    problems: tuple[str, ...] = ()
    skills: tuple[str, ...] = ()
    sensors: tuple[str, ...] = ()


class AfterStep(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Matches an executed step by its typed fields: its schema (empty: any) and arguments it has."""

    schema: str = ""
    with_args: tuple[str, ...] = ()
    """Arguments the step must have (in any position), e.g. ``("red_block",)``."""

    def matches(self, step: Step) -> bool:
        return (not self.schema or step.schema == self.schema) and set(self.with_args) <= set(step.args)


class Disturb(Message, tag="disturb"):
    """Arm a scenario disturbance that fires once, right after the next executed step that matches
    ``after`` and before that step's outcome is observed: a `Push` through the physics, or (``stop``)
    talos going down: it answers that step, refuses every later request and exits.

    Give at most one of ``push`` and ``stop``; neither disarms. A later `Disturb` replaces an armed one.
    """

    after: AfterStep
    push: Push | None = None
    stop: bool = False


class Armed(Message, tag="armed"):
    """The disturbance is armed (``armed`` false: none is)."""

    after: AfterStep
    armed: bool = True


# events ----------------------------------------------------------------------------------------
class WorldSample(Message, tag="world_sample"):
    """A state of the world: after an executed step or a push, or at the end of an imagined rollout."""

    state: ObservedState
    source: Literal["executed", "imagined", "pushed"]
    #: the step that led to this state (the last one run, for a rollout); None after a push.
    step: Step | None = None
    success: bool = True
    #: the rollout this state was imagined in (``source == "imagined"``).
    rollout_id: str = ""


class WorldFrame(Message, tag="world_frame"):
    """The moving world while a step executes: poses at most `FRAME_RATE` times a simulated second."""

    time: float
    """Simulated seconds."""
    poses: dict[str, BodyPose]
    gripper_opening: float
    tool_position: tuple[float, float, float]
    """The tool point, midway between the finger pads."""
    step: Step | None = None


FRAME_RATE = 25.0
"""Frames a simulated second on ``world/frames``."""

HEALTH = health_endpoint(SERVICE)
EXECUTE = Endpoint(SERVICE, "execute", Execute, Executed)
SIMULATE = Endpoint(SERVICE, "simulate", Simulate, Simulated)
OBSERVE = Endpoint(SERVICE, "observe", Observe, Observation)
RESET = Endpoint(SERVICE, "reset", Reset, Observation)
LOAD_SCENE = Endpoint(SERVICE, "load_scene", LoadScene, Observation)
PUSH = Endpoint(SERVICE, "push", Push, Observation)
CHECK_DOMAIN = Endpoint(SERVICE, "check_domain", CheckDomain, DomainChecked)
DISTURB = Endpoint(SERVICE, "disturb", Disturb, Armed)

WORLD_STATES = Topic("world/states", WorldSample)
WORLD_FRAMES = Topic("world/frames", WorldFrame)

Request = Execute | Simulate | Observe | Reset | LoadScene | Push | Disturb | CheckDomain
Reply = Executed | Simulated | Observation | Armed | DomainChecked

ENDPOINTS = (HEALTH, EXECUTE, SIMULATE, OBSERVE, RESET, LOAD_SCENE, PUSH, DISTURB, CHECK_DOMAIN)
TOPICS = (WORLD_STATES, WORLD_FRAMES)
