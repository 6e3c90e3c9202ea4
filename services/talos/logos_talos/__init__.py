"""Talos: the physical world of LOGOS, a MuJoCo simulation of a pick-and-place table.

Layers (no bus code here):
- ``model``: the MJCF of a ``SceneSpec`` (dm_control.mjcf): table, free blocks, open-top bins,
  static obstacles, a Cartesian gantry with a two-finger friction gripper;
- ``sensing``: names resolved to MuJoCo ids (``Layout``) and facts derived by the sensors (``observe``);
- ``controllers``: step validation and the runner of skills (motion primitives, execution monitors);
- ``skills``: one module per domain, its skills registered by schema name and its sensors by predicate;
- ``world``: ``World`` — observe, execute, simulate on a copy, snapshot/restore, external pushes;
- ``recording``: ``Recorder`` — Rerun recordings of executed and imagined worlds;
- ``scenarios``: ready-made plans and scene variants.
"""

import os

# Headless rendering only works with EGL here; dm_control reads this when it is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

from logos_talos.controllers import validate  # noqa: E402
from logos_talos.scenarios import pick_and_place, wall_scene, with_block  # noqa: E402
from logos_talos.skills import SkillSet, check_domain, skills_for  # noqa: E402
from logos_talos.world import Snapshot, World  # noqa: E402

__all__ = ["Recorder", "SkillSet", "Snapshot", "World", "check_domain", "pick_and_place", "skills_for", "validate",
           "wall_scene", "with_block"]


def __getattr__(name: str):
    if name == "Recorder":  # rerun takes about a second to import: only when asked for
        from logos_talos.recording import Recorder

        return Recorder
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
