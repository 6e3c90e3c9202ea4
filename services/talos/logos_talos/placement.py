"""Where a scene puts its bodies, checked before the world is built: no two bodies in one place, and
every block and bin, and every point a domain body needs the gripper at, where the gripper can reach it.

Boxes are compared axis-aligned (blocks, bins, obstacles and domain bodies stand upright on the table);
a block inside a bin's inner volume, or inside a volume a domain body holds (a drawer's tray), is in
it, not in its walls. A domain body's boxes come from its kind (`logos_talos.bodies`).
"""

from __future__ import annotations

from logos_shared.world import SceneSpec
from logos_talos.skills import NoSkills, skills_for

#: bodies may touch; they overlap when one goes this far into the other on every axis, metres.
OVERLAP = 0.001


def _box(centre: tuple[float, float, float], size: tuple[float, float, float]) -> tuple[tuple[float, ...], ...]:
    return tuple((c - s / 2, c + s / 2) for c, s in zip(centre, size))


def _overlap(a, b) -> bool:
    return all(lo_a < hi_b - OVERLAP and lo_b < hi_a - OVERLAP for (lo_a, hi_a), (lo_b, hi_b) in zip(a, b))


def _inside(inner, outer) -> bool:
    return all(lo_o - OVERLAP <= lo_i and hi_i <= hi_o + OVERLAP for (lo_i, hi_i), (lo_o, hi_o) in zip(inner, outer))


def placement_problems(scene: SceneSpec) -> list[str]:
    """One line per body that shares its place with another, sits inside the table, or is out of reach,
    and per domain body of a kind the scene's domain does not know."""
    problems: list[str] = []
    boxes: list[tuple[str, str, tuple]] = []
    holds: dict[str, tuple] = {}
    kinds = {}
    if scene.bodies:
        try:
            kinds = skills_for(scene.domain).bodies
        except NoSkills as exc:
            return [str(exc)]
    for body in scene.bodies:
        kind = kinds.get(body.kind)
        if kind is None:
            problems.append(f"body {body.name} is a {body.kind}, which logos_talos.skills.{scene.domain} has no "
                            f"body kind for (known: {', '.join(sorted(kinds)) or 'none'})")
            continue
        try:
            kind.settings(body)
        except ValueError as exc:
            problems.append(str(exc))
            continue
        boxes += [(body.kind.lower(), body.name, box) for box in kind.boxes(body)]
        holds[body.name] = kind.holds(body)
        lo, hi = scene.gripper.reach_min, scene.gripper.reach_max
        for point in kind.reach_points(body):
            if any(not (lo_a <= p <= hi_a) for lo_a, p, hi_a in zip(lo, point, hi)):
                where = tuple(round(v, 3) for v in point)
                problems.append(f"{body.kind.lower()} {body.name} needs the gripper at {where}, out of its reach "
                                f"{lo} .. {hi}")
    for b in scene.blocks:
        boxes.append(("block", b.name, _box(b.pose.position, b.size)))
    for o in scene.obstacles:
        boxes.append(("obstacle", o.name, _box(o.pose.position, o.size)))
    inner_of: dict[str, tuple] = {}
    for b in scene.bins:
        x, y, z = b.pose.position
        boxes.append(("bin", b.name, _box((x, y, z + b.size[2] / 2), b.size)))
        hx, hy = b.inner_half_extents
        inner_of[b.name] = ((x - hx, x + hx), (y - hy, y + hy), (b.floor_top_z, z + b.size[2] + 1.0))
    boxes.sort(key=lambda entry: (entry[1], entry[0]))  # pairs named in the order of their names
    for i, (kind_a, a, box_a) in enumerate(boxes):
        for kind_b, b, box_b in boxes[i + 1:]:
            if a == b or not _overlap(box_a, box_b):  # one body's own boxes may touch
                continue
            if kind_b == "bin" and kind_a == "block" and _inside(box_a, inner_of[b]):
                continue
            if kind_a == "bin" and kind_b == "block" and _inside(box_b, inner_of[a]):
                continue
            if kind_a == "block" and any(_inside(box_a, h) for h in holds.get(b, ())):
                continue
            if kind_b == "block" and any(_inside(box_b, h) for h in holds.get(a, ())):
                continue
            where = tuple(round((max(p[0], q[0]) + min(p[1], q[1])) / 2, 3) for p, q in zip(box_a, box_b))
            problems.append(f"{kind_a} {a} and {kind_b} {b} are in one place (around {where})")
    top = scene.table.top_z
    for kind, name, box in boxes:
        if box[2][0] < top - OVERLAP:
            problems.append(f"{kind} {name} reaches {top - box[2][0]:.3f} m into the table (its bottom is at "
                            f"{box[2][0]:.3f}, the table top at {top:.3f})")
    lo, hi = scene.gripper.reach_min, scene.gripper.reach_max
    for b in scene.blocks:
        if any(not (lo_a <= p <= hi_a) for lo_a, p, hi_a in zip(lo, b.pose.position, hi)):
            problems.append(f"block {b.name} at {b.pose.position} is out of the gripper's reach {lo} .. {hi}")
    for b in scene.bins:
        if any(not (lo_a <= p <= hi_a) for lo_a, p, hi_a in zip(lo[:2], b.pose.position[:2], hi[:2])):
            problems.append(f"bin {b.name} at {b.pose.position} is out of the gripper's reach {lo} .. {hi}")
    return problems
