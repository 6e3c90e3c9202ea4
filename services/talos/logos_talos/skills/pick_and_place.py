"""The pick-and-place skills: a Cartesian gantry with a two-finger friction gripper, blocks and bins.

One skill per process schema of ``ontology/domains/pick_and_place/schemas.ttl`` and one sensor per
predicate, registered on `SKILLS`; the domain's consistency check compares the two.
"""

from __future__ import annotations

import mujoco
import numpy as np

from logos_shared.facts import Fact
from logos_shared.world import (ELSEWHERE, HOME, Collision, GraspFailed, InvalidStep, ObjectDropped, Overloaded, Slipped,
                                Step, Unreachable)
from logos_talos.controllers import DROP_DISTANCE, Guard, Runner, StepFailed, vec3
from logos_talos.model import PAD_HALF
from logos_talos.sensing import ARM_AT_TOLERANCE, RESTING_TOLERANCE, Contacts, Layout, Percept, held_blocks, observe
from logos_talos.skills import SkillSet

SKILLS = SkillSet("pick_and_place", kinds={"Place": ("Block", "Bin", "Pose")})

#: pre-grasp: the pads' lower edges pass this far above the block's top.
PREGRASP_CLEARANCE = 0.03
FINGER_CLOSE_TIME, FINGER_OPEN_TIME = 0.6, 0.5
RELEASE_SETTLE_TIME = 1.5
#: free space kept between blocks set side by side (along x) in a bin or on the table.
SLOT_MARGIN = 0.005
#: free space kept beside a block along y, where the fingers open: a pad opens to ``finger_open`` from
#: the block's centre and its finger bar is about 1.6 cm wide.
FINGER_ROOM = 0.02
#: a carried block's bottom passes this far above the highest block or rim.
PASS_CLEARANCE = 0.03
#: a block is let go this far above its support (it settles the rest).
SET_DOWN_GAP = 0.002
#: spacing of the candidate spots for PutDown.
SPOT_PITCH = 0.02


# --------------------------------------------------------------------------------------------- skills


def _pair(a: int, b: int) -> frozenset[int]:
    return frozenset((a, b))


def _held(layout: Layout, data: mujoco.MjData) -> list[str]:
    mujoco.mj_forward(layout.model, data)
    return held_blocks(layout, Contacts(layout, data))


def _require_reach(layout: Layout, target: str, *points: np.ndarray) -> None:
    for p in points:
        beyond = layout.beyond_reach(p)
        if beyond is not None:
            axis, bound, limit = beyond
            raise StepFailed(Unreachable(target, vec3(p), layout.limits, joint=layout.names.joints[axis],
                                         bound=bound, limit=limit))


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
    d.ctrl[lay.squeeze_ctrl] = 0.0
    run.guard(Guard())
    tool = lay.tool(d)
    if tool[2] < pre_z:  # rise first: from beside a block or a tower, a slanted path would sweep it
        run.move(np.array([tool[0], tool[1], pre_z]))
    run.move(pre)
    run.fingers(close=False, duration=FINGER_OPEN_TIME)
    # Descending around the block, a graze of the target block is tolerated; arm_at is checked after.
    run.guard(Guard(allowed={_pair(lay.gripper, info.entity)}))
    run.move(grasp, speed=run.g.max_speed / 2)
    if np.linalg.norm(lay.tool(d) - lay.block_pos(d, block)) > ARM_AT_TOLERANCE:
        raise StepFailed(Collision(block, float(d.time), vec3(lay.block_pos(d, block))))


def _grasp(run: Runner, step: Step, force: float) -> None:
    """Close the fingers with ``force`` newtons each on the block between them and lift it off its support."""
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
    run.fingers(close=True, duration=FINGER_CLOSE_TIME, force=force)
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
    # From here the block is carried: the monitors watch its slip in the fingers and the lift's load.
    run.guard(Guard(allowed=allowed, held=block))
    try:
        run.move(lift, speed=run.g.max_speed / 2)
        run.wait(0.1)
    except StepFailed as exc:
        if isinstance(exc.failure, (Slipped, Overloaded)):
            _let_go(run, block)
        raise
    slip = lay.block_pos(d, block) - lay.tool(d) - offset
    if np.linalg.norm(slip) > DROP_DISTANCE or block not in _held(lay, d):
        failure = GraspFailed(f"{block} not lifted with the gripper (slip {np.linalg.norm(slip):.3f} m)")
        _let_go(run, block)
        raise StepFailed(failure)


def _let_go(run: Runner, block: str) -> None:
    """Open the fingers on a block that is not held as it should be, so the step ends in a defined state."""
    lay, d = run.layout, run.data
    run.guard(Guard(allowed={_pair(lay.gripper, lay.blocks[block].entity)}))
    run.fingers(close=False, duration=FINGER_OPEN_TIME)
    t_open = float(d.time)
    run.wait(RELEASE_SETTLE_TIME, until=lambda: d.time - t_open > 0.2 and lay.block_speed(d, block) < 0.005)


@SKILLS.skill("Grasp", params=("Gripper", "Block", "Surface"), budget=5.0, senses=("holding", "gripper_empty", "on"))
def grasp(run: Runner, step: Step) -> None:
    """Close the fingers with the normal grip force on the block between them and lift it off its support."""
    _grasp(run, step, run.g.grip_force)


@SKILLS.skill("GraspFirmly", params=("Gripper", "Block", "Surface"), budget=5.0,
              senses=("holding", "gripper_empty", "on"))
def grasp_firmly(run: Runner, step: Step) -> None:
    """Close the fingers with the firm grip force (the fingers' rating) and lift the block off its support."""
    _grasp(run, step, run.g.firm_grip_force)


def _move_to_place(run: Runner, step: Step, via_waypoint: bool, speed: float) -> None:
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
        run.move(p, speed=speed)


SKILLS.skill("Unstack", params=("Gripper", "Block", "Block"), budget=5.0,
             senses=("holding", "gripper_empty", "on", "clear"))(grasp)


@SKILLS.skill("MoveToPlace", params=("Gripper", "Block", "Place", "Bin"), budget=8.0, senses=("arm_at", "holding"))
def move_to_place(run: Runner, step: Step) -> None:
    """Carry the held block straight to above a bin at the normal carry speed."""
    _move_to_place(run, step, via_waypoint=False, speed=run.g.carry_speed)


@SKILLS.skill("MoveToPlaceSlowly", params=("Gripper", "Block", "Place", "Bin"), budget=14.0,
              senses=("arm_at", "holding"))
def move_to_place_slowly(run: Runner, step: Step) -> None:
    """Carry the held block straight to above a bin at the slow carry speed (gentle on a heavy load)."""
    _move_to_place(run, step, via_waypoint=False, speed=run.g.slow_carry_speed)


@SKILLS.skill("MoveToPlaceViaWaypoint", params=("Gripper", "Block", "Place", "Bin"), budget=10.0,
              senses=("arm_at", "holding"))
def move_to_place_via_waypoint(run: Runner, step: Step) -> None:
    """Carry the held block to above a bin over a high waypoint."""
    _move_to_place(run, step, via_waypoint=True, speed=run.g.carry_speed)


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
    in_bin = [n for n in lay.blocks if n != block and lay.inside_bin(lay.block_pos(d, n), bin_name)]
    entities = {lay.blocks[n].entity for n in in_bin}
    allowed = {_pair(info.entity, binfo.entity)} | {_pair(info.entity, e) for e in entities}
    # Over a free slot of the bin (so it lands on no block already there), lower the block, stopping
    # early if it touches the floor or a block.
    tool = lay.tool(d)
    offset = lay.block_pos(d, block) - tool
    slot = bin_slot(lay, d, bin_name, block, in_bin) - offset[:2]
    bottom = lay.block_bottom(d, block)
    goal_bottom = binfo.spec.floor_top_z + SET_DOWN_GAP
    over = np.array([slot[0], slot[1], tool[2]])
    low = np.array([slot[0], slot[1], tool[2] - max(bottom - goal_bottom, 0.0)])
    run.guard(Guard(held=block, allowed=allowed))
    run.move(over, speed=run.g.max_speed / 2)
    run.guard(Guard(held=block, allowed=allowed, stop_on={binfo.entity, *entities}))
    run.move(low, speed=run.g.max_speed / 2)
    run.guard(Guard(allowed=allowed | {_pair(lay.gripper, info.entity)}))
    run.fingers(close=False, duration=FINGER_OPEN_TIME)
    t_open = float(d.time)
    run.wait(RELEASE_SETTLE_TIME, until=lambda: d.time - t_open > 0.2 and lay.block_speed(d, block) < 0.005)
    run.move(over, speed=run.g.max_speed / 2)
    run.move(binfo.approach, speed=run.g.max_speed / 2)
    run.wait(0.1)
    if Fact("in", (block, bin_name)) not in observe(lay, d).facts:  # bounced out, or landed on a wall
        raise StepFailed(ObjectDropped(block, float(d.time), vec3(lay.block_pos(d, block))))


def bin_slot(lay: Layout, d: mujoco.MjData, bin_name: str, block: str, in_bin: list[str]) -> np.ndarray:
    """Where in the bin (world x, y) the block goes: the free slot nearest the bin's centre.

    Slots are a grid over the bin's floor: a block width plus a margin apart along x, and along y
    far enough apart for the fingers to open between neighbours; a slot is free when no block in the
    bin is that close to it. With every slot taken, the centre (the block lands on top of others).
    """
    binfo = lay.bins[bin_name]
    half = lay.blocks[block].half[:2]
    room = _room(lay.scene.gripper.finger_open, half)
    pitch = 2 * half + room
    inner = np.array(binfo.spec.inner_half_extents) - room / 2
    counts = np.maximum(1, np.floor(2 * inner / pitch + 1e-9).astype(int))
    axes = [(np.arange(n) - (n - 1) / 2) * p for n, p in zip(counts, pitch)]
    slots = sorted(((x, y) for x in axes[0] for y in axes[1]), key=lambda s: (s[0] ** 2 + s[1] ** 2, s))
    others = [(binfo.rot.T @ (lay.block_pos(d, n) - binfo.centre))[:2] for n in in_bin]
    for slot in slots:
        if all(np.any(np.abs(np.array(slot) - o) >= half + lay.blocks[n].half[:2] + room / 2)
               for n, o in zip(in_bin, others)):
            return (binfo.centre + binfo.rot @ np.array([slot[0], slot[1], 0.0]))[:2]
    return binfo.centre[:2].copy()


def _room(finger_open: float, half: np.ndarray) -> np.ndarray:
    """Free space to keep beside a block set down: a margin along x, the opening fingers along y."""
    return np.array([SLOT_MARGIN, max(SLOT_MARGIN, finger_open + FINGER_ROOM - half[1])])


def _safe_height(lay: Layout, d: mujoco.MjData, held: str, run: Runner) -> float:
    """Tool height at which the held block passes over every other block and bin with room to spare."""
    info = lay.blocks[held]
    offset = lay.block_pos(d, held)[2] - lay.tool(d)[2]
    tops = [lay.block_pos(d, n)[2] + i.half[2] for n, i in lay.blocks.items() if n != held]
    tops += [b.spec.rim_z for b in lay.bins.values()]
    lowest_bottom = max(tops, default=lay.table_top) + PASS_CLEARANCE
    return max(lay.table_top + run.g.carry_height, lowest_bottom + info.half[2] - offset)


def _set_down(run: Runner, block: str, xy: np.ndarray, support_top: float, support: int, target: str) -> None:
    """Carry the held block over ``xy`` at a safe height, lower it onto the support, let go and rise."""
    lay, d = run.layout, run.data
    info = lay.blocks[block]
    tool = lay.tool(d)
    offset = lay.block_pos(d, block) - tool
    safe = _safe_height(lay, d, block, run)
    up = np.array([tool[0], tool[1], max(safe, tool[2])])
    above = np.array([xy[0] - offset[0], xy[1] - offset[1], up[2]])
    place = np.array([above[0], above[1], support_top + info.half[2] + SET_DOWN_GAP - offset[2]])
    _require_reach(lay, target, up, above, place)
    run.guard(Guard(held=block))
    run.move(up)
    run.move(above)
    touching = {_pair(info.entity, support)}
    run.guard(Guard(held=block, allowed=touching, stop_on={support}))
    run.move(place, speed=run.g.max_speed / 3)
    run.guard(Guard(allowed=touching | {_pair(lay.gripper, info.entity)}))
    run.fingers(close=False, duration=FINGER_OPEN_TIME)
    t_open = float(d.time)
    run.wait(RELEASE_SETTLE_TIME, until=lambda: d.time - t_open > 0.2 and lay.block_speed(d, block) < 0.005)
    run.move(np.array([place[0], place[1], up[2]]), speed=run.g.max_speed / 2)
    run.wait(0.1)


@SKILLS.skill("Stack", params=("Gripper", "Block", "Place", "Block"), budget=12.0,
              senses=("on", "clear", "gripper_empty", "holding", "arm_at"))
def stack(run: Runner, step: Step) -> None:
    """Carry the held block over a clear block, lower it onto it and let go, then rise clear of the tower."""
    lay, d = run.layout, run.data
    _, block, _, target = step.args
    if block not in _held(lay, d):
        raise StepFailed(InvalidStep(f"the gripper is not holding {block}"))
    base = lay.blocks[target]
    pos = lay.block_pos(d, target)
    _set_down(run, block, pos[:2], pos[2] + base.half[2], base.entity, target)
    if Fact("on", (block, target)) not in observe(lay, d).facts:  # slid off, or the tower fell
        raise StepFailed(ObjectDropped(block, float(d.time), vec3(lay.block_pos(d, block))))


@SKILLS.skill("PutDown", params=("Gripper", "Block", "Place", "Surface"), budget=12.0,
              senses=("on", "gripper_empty", "holding", "arm_at"))
def put_down(run: Runner, step: Step) -> None:
    """Set the held block down on the free spot of the table nearest the gripper, let go and rise."""
    lay, d = run.layout, run.data
    _, block, _, surface = step.args
    if block not in _held(lay, d):
        raise StepFailed(InvalidStep(f"the gripper is not holding {block}"))
    spot = free_spot(lay, d, block)
    if spot is None:
        raise StepFailed(InvalidStep(f"no free spot on {surface} within reach for {block}"))
    _set_down(run, block, spot, lay.table_top, lay.entity[surface], surface)
    if Fact("on", (block, surface)) not in observe(lay, d).facts:
        raise StepFailed(ObjectDropped(block, float(d.time), vec3(lay.block_pos(d, block))))


def free_spot(lay: Layout, d: mujoco.MjData, block: str) -> np.ndarray | None:
    """The point of a grid over the table, within reach, that is clear of every other block, bin and
    obstacle by a margin and nearest the gripper; None when there is none."""
    half = lay.blocks[block].half[:2]
    room = _room(lay.scene.gripper.finger_open, half)
    keep_out: list[tuple[np.ndarray, np.ndarray]] = []  # (centre xy, half extents xy)
    keep_out += [(lay.block_pos(d, n)[:2], i.half[:2]) for n, i in lay.blocks.items() if n != block]
    keep_out += [(b.centre[:2], np.array(b.spec.size[:2]) / 2) for b in lay.bins.values()]
    keep_out += [(np.array(o.pose.position[:2]), np.array(o.size[:2]) / 2) for o in lay.scene.obstacles]
    table = lay.scene.table
    lo = np.maximum(np.array(table.pose.position[:2]) - np.array(table.size[:2]) / 2 + half, lay.reach_min[:2])
    hi = np.minimum(np.array(table.pose.position[:2]) + np.array(table.size[:2]) / 2 - half, lay.reach_max[:2])
    tool = lay.tool(d)[:2]
    best, best_d = None, np.inf
    for x in np.arange(lo[0], hi[0] + 1e-9, SPOT_PITCH):
        for y in np.arange(lo[1], hi[1] + 1e-9, SPOT_PITCH):
            p = np.array([x, y])
            if any(np.all(np.abs(p - c) < h + half + room) for c, h in keep_out):
                continue
            dist = float(np.linalg.norm(p - tool))
            if dist < best_d:
                best, best_d = p, dist
    return best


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
    """on(block, table): resting on the table top; on(block, other): resting on the other block's top."""
    lay, d = p.layout, p.data
    facts = []
    for name in lay.blocks:
        if name in p.held:
            continue
        bottom = lay.block_bottom(d, name)
        if lay.table_geom in p.supports[name] and abs(bottom - lay.table_top) < RESTING_TOLERANCE:
            facts.append(Fact("on", (name, lay.scene.table.name)))
        for other in _resting_on(p, name):
            facts.append(Fact("on", (name, other)))
    return facts


def _resting_on(p: Percept, name: str) -> list[str]:
    """The blocks ``name`` rests on: in contact from below, their top at its bottom, it over their top."""
    lay, d = p.layout, p.data
    pos, bottom = lay.block_pos(d, name), lay.block_bottom(d, name)
    out = []
    for other, info in lay.blocks.items():
        if other == name or info.geom not in p.supports[name]:
            continue
        below = lay.block_pos(d, other)
        top = below[2] + info.half[2]
        if abs(bottom - top) < RESTING_TOLERANCE and np.all(np.abs(pos[:2] - below[:2]) < info.half[:2]):
            out.append(other)
    return out


@SKILLS.sensor("clear")
def sense_clear(p: Percept) -> list[Fact]:
    """clear(block): no other block rests on it."""
    lay = p.layout
    covered = {lay.blocks[n].geom for n in lay.blocks} & set().union(*p.supports.values())
    return [Fact("clear", (name,)) for name, info in lay.blocks.items() if info.geom not in covered]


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
