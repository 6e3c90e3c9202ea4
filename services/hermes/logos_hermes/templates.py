"""Goal templates: the relations a request can ask for, as data, in one place.

A template names a predicate of the domain, the roles that fill its arguments (each with the type an
entity must have), the words that cue it, and a few English descriptions that the embedding model
compares a request with. Which template a request means is decided by its cue words, by the types
of the entities it names (a block put *on a block* is stacking, *on a table* is placing), and by
embedding similarity. A template is offered only when the domain has its predicate for those types.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Position = Literal["object", "destination", "any"]
"""Where a role's words sit: before any preposition (the thing acted on), after one of the
template's prepositions (where it goes), or anywhere."""


@dataclass(frozen=True)
class Role:
    name: str
    type: str
    """The Concept an entity must be (or descend from) to fill the role."""
    position: Position = "object"
    default: bool = False
    """When no words fill it, use the only entity of this type (the gripper, the bin)."""
    default_when_cued: bool = False
    """Use the default only when one of the template's ``strong_cues`` is present (``trash it``)."""
    default_names: tuple[str, ...] = ()
    """When several entities fit the default, the one with one of these names (the home pose)."""
    default_cues: tuple[str, ...] = ()
    """The cue words that license the default (when empty: the template's ``strong_cues``)."""
    in_fact: bool = True
    """False for roles that are understood but not part of the goal (``let go of the red block``)."""


@dataclass(frozen=True)
class GoalTemplate:
    name: str
    predicate: str
    roles: tuple[Role, ...]
    args: tuple[str, ...]
    """Role names, in the order of the predicate's arguments."""
    prepositions: tuple[str, ...] = ()
    """Prepositions that introduce the destination role."""
    cues: tuple[str, ...] = ()
    """Verbs and words that suggest the template."""
    strong_cues: tuple[str, ...] = ()
    """Words that alone decide it (``trash``, ``gone``) and license a default destination."""
    descriptions: tuple[str, ...] = ()
    summary: str = ""
    question: str = "Where should I put {objects}?"
    """What to ask when the destination is missing."""
    """How the goal reads in English, over role names: ``{object} in {container}``."""
    plural_roles: tuple[str, ...] = field(default=("object",))
    """Roles that may name several entities (each gives one fact)."""


TEMPLATES: tuple[GoalTemplate, ...] = (
    GoalTemplate(
        name="put_in_container",
        predicate="in",
        roles=(Role("object", "Block"),
               Role("container", "Bin", "destination", default=True, default_when_cued=True)),
        args=("object", "container"),
        prepositions=("in", "into", "inside", "within", "to", "towards", "toward"),
        cues=("put", "place", "drop", "move", "throw", "toss", "dump", "load", "insert", "stick", "deposit",
              "transfer", "bring", "carry", "take", "set", "lay", "stash", "store", "pack", "shift", "slide",
              "chuck", "pop", "return", "stow", "drag", "relocate", "deliver", "send", "fill", "park"),
        strong_cues=("discard", "trash", "bin", "dispose", "gone", "away", "remove", "disappear", "vanish", "toss",
                     "throw", "chuck",
                     "junk", "scrap", "dump", "eliminate", "tidy", "clean", "stash", "stow", "hide"),
        descriptions=(
            "put the block in the bin",
            "drop the block into the container",
            "place the cube inside the box",
            "throw the block away in the trash",
            "get rid of the block",
            "i want the block gone",
            "tidy the block away into the basket",
        ),
        summary="{object} in {container}",
    ),
    GoalTemplate(
        name="put_on_surface",
        predicate="on",
        roles=(Role("object", "Block"), Role("surface", "Surface", "destination")),
        args=("object", "surface"),
        prepositions=("on", "onto", "upon", "atop", "to", "over"),
        cues=("put", "place", "set", "leave", "move", "lay", "return", "bring", "carry", "take", "drop", "rest",
              "stand", "keep", "position", "park", "slide", "shift", "transfer", "relocate", "deliver"),
        descriptions=(
            "put the block on the table",
            "place the block onto the table",
            "leave the block on the table",
            "set the cube down on the desk",
        ),
        summary="{object} on {surface}",
    ),
    GoalTemplate(
        name="stack_on_block",
        predicate="on",
        roles=(Role("object", "Block"), Role("base", "Block", "destination")),
        args=("object", "base"),
        prepositions=("on", "onto", "upon", "atop", "over", "above"),
        cues=("stack", "pile", "put", "place", "set", "balance", "lay", "move", "drop"),
        strong_cues=("stack", "pile"),
        descriptions=(
            "stack the block on the other block",
            "put the block on top of another block",
            "pile the cubes on each other",
        ),
        summary="{object} on {base}",
    ),
    GoalTemplate(
        name="hold",
        predicate="holding",
        roles=(Role("gripper", "Gripper", "any", default=True), Role("object", "Block"),
               Role("source", "Surface", "destination", in_fact=False)),
        args=("gripper", "object"),
        prepositions=("off", "from", "outof"),
        cues=("pickup", "pick", "grab", "grasp", "hold", "lift", "take", "seize", "raise", "collect", "fetch",
              "catch", "clutch", "grip", "hoist", "nab", "snatch", "carry", "hand", "give", "get"),
        strong_cues=("pickup", "grab", "grasp", "hold", "lift", "seize", "raise", "grip", "hoist", "clutch",
                     "snatch"),
        descriptions=(
            "pick up the block",
            "grab the block and hold it",
            "lift the cube into the air",
            "hold the block in the gripper",
        ),
        summary="{gripper} holding {object}",
    ),
    GoalTemplate(
        name="open_gripper",
        predicate="gripper_empty",
        roles=(Role("gripper", "Gripper", "any", default=True), Role("object", "Block", in_fact=False)),
        args=("gripper",),
        cues=("open", "letgo", "release", "empty", "unclench", "free", "relax", "loosen", "ungrasp"),
        strong_cues=("open", "letgo", "release", "empty", "unclench", "ungrasp"),
        descriptions=(
            "open the gripper",
            "let go of what you are holding",
            "empty the gripper",
            "release the block",
        ),
        summary="{gripper} empty",
        plural_roles=(),
    ),
    GoalTemplate(
        name="arm_to",
        predicate="arm_at",
        roles=(Role("gripper", "Gripper", "any", default=True),
               Role("place", "Place", "destination", default=True, default_when_cued=True, default_names=("home",),
                    default_cues=("return", "park", "retract", "rest", "reset"))),
        args=("gripper", "place"),
        prepositions=("to", "towards", "toward", "over", "above", "at"),
        cues=("go", "move", "return", "come", "head", "park", "position", "travel", "reach", "hover",
              "retract", "reset"),
        strong_cues=("return", "park", "hover", "retract", "go", "head", "travel", "come", "reset"),
        descriptions=(
            "move the arm back home",
            "go to the home position",
            "return the gripper to its home pose",
            "move the gripper above the block",
        ),
        summary="{gripper} at {place}",
        question="Where should the gripper go?",
        plural_roles=(),
    ),
)

BY_NAME: dict[str, GoalTemplate] = {t.name: t for t in TEMPLATES}
