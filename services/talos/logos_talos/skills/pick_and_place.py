"""The pick-and-place skills: a Cartesian gantry with a two-finger friction gripper, blocks and bins.

One skill per process schema of ``ontology/domains/pick_and_place/schemas.ttl`` and one sensor per
predicate, registered on `SKILLS`; the domain's consistency check compares the two.
"""

from __future__ import annotations

import mujoco
import numpy as np

from logos_shared.facts import Fact
from logos_shared.world import ELSEWHERE, HOME, Collision, GraspFailed, InvalidStep, ObjectDropped, Step, Unreachable
from logos_talos.controllers import DROP_DISTANCE, Guard, Runner, StepFailed, vec3
from logos_talos.model import PAD_HALF
from logos_talos.sensing import ARM_AT_TOLERANCE, RESTING_TOLERANCE, Contacts, Layout, Percept, held_blocks, observe
from logos_talos.skills import SkillSet

SKILLS = SkillSet("pick_and_place", kinds={"Place": ("Block", "Bin", "Pose")})

#: pre-grasp: the pads' lower edges pass this far above the block's top.
PREGRASP_CLEARANCE = 0.03
FINGER_CLOSE_TIME, FINGER_OPEN_TIME = 0.6, 0.5
RELEASE_SETTLE_TIME = 1.5
#: Release lowers the block until its bottom is this far below the rim (or just above the floor).
RELEASE_DEPTH = 0.03


# --------------------------------------------------------------------------------------------- skills


def _pair(a: int, b: int) -> frozenset[int]:
    return frozenset((a, b))


def _held(layout: Layout, data: mujoco.MjData) -> list[str]:
    mujoco.mj_forward(layout.model, data)
    return held_blocks(layout, Contacts(layout, data))


def _require_reach(layout: Layout, target: str, *points: np.ndarray) -> None:
    for p in points:
        if not layout.in_reach(p):
            raise StepFailed(Unreachable(target, vec3(p), layout.limits))


@SKILLS.skill("MoveToPreGrasp", params=("Gripper", "Place", "Block"), budget=8.0, senses=("arm_at",))
def move_to_pregrasp(run: Runner, step: Step) -> None:
    """Move the empty gripper from where it is to around a block, ready to grasp it."""
    lay, d = run.layout, run.data
    _, _, block = step.args
    held = _held(lay, d)
    if held:
        raise StepFailed(InvalidStep(f"gripper is holding {held[0]}; release it first"))
    info = lay.blocks[block]
    grasp = lay.block_pos(d, block)
    top = grasp[2] + info.half[2]
    pre_z = max(lay.table_top + run.g.carry_height, top + PAD_HALF[2] + PREGRASP_CLEARANCE)
    pre = np.array([grasp[0], grasp[1], pre_z])
    _require_reach(lay, block, pre, grasp)
    d.ctrl[lay.finger_ctrl] = run.g.finger_open
    run.guard(Guard())
    run.move(pre)
    run.fingers(close=False, duration=FINGER_OPEN_TIME)
    # Descending around the block, a graze of the target block is tolerated; arm_at is checked after.
    run.guard(Guard(allowed={_pair(lay.gripper, info.entity)}))
    run.move(grasp, speed=run.g.max_speed / 2)
    if np.linalg.norm(lay.tool(d) - lay.block_pos(d, block)) > ARM_AT_TOLERANCE:
        raise StepFailed(Collision(block, float(d.time), vec3(lay.block_pos(d, block))))


@SKILLS.skill("Grasp", params=("Gripper", "Block", "Surface"), budget=5.0, senses=("holding", "gripper_empty", "on"))
def grasp(run: Runner, step: Step) -> None:
    """Close the fingers on the block between them and lift it off its support."""
    lay, d = run.layout, run.data
    _, block, surface = step.args
    info = lay.blocks[block]
    held = _held(lay, d)
    if held:
        raise StepFailed(InvalidStep(f"gripper is already holding {held[0]}"))
    # The fingers close wherever the tool is: if the block is not between them, physics says so.
    surface_e = lay.entity[surface]
    allowed = {_pair(lay.gripper, info.entity), _pair(info.entity, surface_e)}
    run.guard(Guard(allowed=allowed))
    run.fingers(close=True, duration=FINGER_CLOSE_TIME)
    contacts = Contacts(lay, d)
    left = contacts.touching(lay.pads[0], info.geom)
    right = contacts.touching(lay.pads[1], info.geom)
    if not (left and right):
        width = 2 * float(np.min(info.half[:2]))
        if lay.opening(d) < 0.5 * width:
            reason = f"fingers closed without {block} between them"
        else:
            reason = f"only {'the left' if left else 'the right' if right else 'no'} pad touches {block}"
        run.fingers(close=False, duration=FINGER_OPEN_TIME)
        raise StepFailed(GraspFailed(reason))
    offset = lay.block_pos(d, block) - lay.tool(d)
    tool = lay.tool(d)
    lift = np.array([tool[0], tool[1], max(tool[2] + 0.05, lay.table_top + run.g.carry_height)])
    _require_reach(lay, block, lift)
    run.guard(Guard(allowed=allowed))  # the block is not yet "held": its slip is checked below
    run.move(lift, speed=run.g.max_speed / 2)
    run.wait(0.1)
    slip = lay.block_pos(d, block) - lay.tool(d) - offset
    if np.linalg.norm(slip) > DROP_DISTANCE or block not in _held(lay, d):
        # Let go of a slipping block, so the step ends in a defined state.
        failure = GraspFailed(f"{block} slipped: not lifted with the gripper (slip {np.linalg.norm(slip):.3f} m)")
        run.guard(Guard(allowed={_pair(lay.gripper, info.entity)}))
        run.fingers(close=False, duration=FINGER_OPEN_TIME)
        t_open = float(d.time)
        run.wait(RELEASE_SETTLE_TIME, until=lambda: d.time - t_open > 0.2 and lay.block_speed(d, block) < 0.005)
        raise StepFailed(failure)


def _move_to_place(run: Runner, step: Step, via_waypoint: bool) -> None:
    lay, d = run.layout, run.data
    _, block, _, bin_name = step.args
    if block not in _held(lay, d):
        raise StepFailed(InvalidStep(f"the gripper is not holding {block}"))
    target = lay.bins[bin_name].approach
    points = [target]
    if via_waypoint:
        z = lay.table_top + run.g.waypoint_height
        tool = lay.tool(d)
        points = [np.array([tool[0], tool[1], z]), np.array([target[0], target[1], z]), target]
    _require_reach(lay, bin_name, *points)
    run.guard(Guard(held=block))
    for p in points:
        run.move(p)


@SKILLS.skill("MoveToPlace", params=("Gripper", "Block", "Place", "Bin"), budget=8.0, senses=("arm_at", "holding"))
def move_to_place(run: Runner, step: Step) -> None:
    """Carry the held block straight to above a bin."""
    _move_to_place(run, step, via_waypoint=False)


@SKILLS.skill("MoveToPlaceViaWaypoint", params=("Gripper", "Block", "Place", "Bin"), budget=10.0,
              senses=("arm_at", "holding"))
def move_to_place_via_waypoint(run: Runner, step: Step) -> None:
    """Carry the held block to above a bin over a high waypoint."""
    _move_to_place(run, step, via_waypoint=True)


@SKILLS.skill("Release", params=("Gripper", "Block", "Bin"), budget=6.0, senses=("in", "gripper_empty", "holding"))
def release(run: Runner, step: Step) -> None:
    """Lower the held block into the bin and open the fingers."""
    lay, d = run.layout, run.data
    _, block, bin_name = step.args
    binfo = lay.bins[bin_name]
    info = lay.blocks[block]
    if block not in _held(lay, d):
        raise StepFailed(InvalidStep(f"the gripper is not holding {block}"))
    if not lay.inside_bin(lay.block_pos(d, block), bin_name, check_height=False):
        raise StepFailed(InvalidStep(f"{block} is not over {bin_name}"))
    in_bin = {i.entity for n, i in lay.blocks.items() if n != block and lay.inside_bin(lay.block_pos(d, n), bin_name)}
    allowed = {_pair(info.entity, binfo.entity)} | {_pair(info.entity, e) for e in in_bin}
    # Lower the block into the bin, stopping early if it touches the floor or a block already there.
    bottom = lay.block_bottom(d, block)
    goal_bottom = max(binfo.spec.rim_z - RELEASE_DEPTH, binfo.spec.floor_top_z + 0.005)
    tool = lay.tool(d)
    low = np.array([tool[0], tool[1], tool[2] - max(bottom - goal_bottom, 0.0)])
    run.guard(Guard(held=block, allowed=allowed, stop_on={binfo.entity, *in_bin}))
    run.move(low, speed=run.g.max_speed / 2)
    run.guard(Guard(allowed=allowed | {_pair(lay.gripper, info.entity)}))
    run.fingers(close=False, duration=FINGER_OPEN_TIME)
    t_open = float(d.time)
    run.wait(RELEASE_SETTLE_TIME, until=lambda: d.time - t_open > 0.2 and lay.block_speed(d, block) < 0.005)
    run.move(binfo.approach, speed=run.g.max_speed / 2)
    run.wait(0.1)
    if Fact("in", (block, bin_name)) not in observe(lay, d).facts:  # bounced out, or landed on a wall
        raise StepFailed(ObjectDropped(block, float(d.time), vec3(lay.block_pos(d, block))))


# -------------------------------------------------------------------------------------------- sensors


@SKILLS.sensor("holding")
def sense_holding(p: Percept) -> list[Fact]:
    """holding(gripper, block): both pads touch the block and nothing else holds it up."""
    return [Fact("holding", (p.gripper, name)) for name in p.held]


@SKILLS.sensor("gripper_empty")
def sense_gripper_empty(p: Percept) -> list[Fact]:
    return [] if p.held else [Fact("gripper_empty", (p.gripper,))]


@SKILLS.sensor("in")
def sense_in(p: Percept) -> list[Fact]:
    """in(block, bin): resting on the bin's floor, or on a block already found to be in that bin."""
    lay, d = p.layout, p.data
    in_bin: dict[str, str] = {}
    changed = True
    while changed:
        changed = False
        for name in lay.blocks:
            if name in in_bin or name in p.held:
                continue
            pos = lay.block_pos(d, name)
            for bin_name, binfo in lay.bins.items():
                if not lay.inside_bin(pos, bin_name):
                    continue
                below = p.supports[name]
                stacked = any(lay.blocks[o].geom in below for o, b in in_bin.items() if b == bin_name)
                if binfo.floor_geom in below or stacked:
                    in_bin[name] = bin_name
                    changed = True
                    break
    return [Fact("in", (name, bin_name)) for name, bin_name in in_bin.items()]


@SKILLS.sensor("on")
def sense_on(p: Percept) -> list[Fact]:
    """on(block, table): resting on the table top."""
    lay, d = p.layout, p.data
    return [Fact("on", (name, lay.scene.table.name)) for name in lay.blocks
            if name not in p.held and lay.table_geom in p.supports[name]
            and abs(lay.block_bottom(d, name) - lay.table_top) < RESTING_TOLERANCE]


@SKILLS.sensor("arm_at")
def sense_arm_at(p: Percept) -> list[Fact]:
    """arm_at(gripper, place): a bin's or home's approach pose first, then the nearest block, else elsewhere."""
    lay, d = p.layout, p.data
    tool = lay.tool(d)
    for name in (*lay.bins, HOME):
        if np.linalg.norm(tool - lay.place_position(name, d)) < ARM_AT_TOLERANCE:
            return [Fact("arm_at", (p.gripper, name))]
    best, best_d = ELSEWHERE, ARM_AT_TOLERANCE
    for name in lay.blocks:
        dist = float(np.linalg.norm(tool - lay.block_pos(d, name)))
        if dist < best_d:
            best, best_d = name, dist
    return [Fact("arm_at", (p.gripper, best))]
