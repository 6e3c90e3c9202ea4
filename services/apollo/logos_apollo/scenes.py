"""`logos scene load`: the scene talos built becomes the HCG's world, through the gated commit.

The scene's bodies are upserted as entities (an entity of the same name keeps its uuid, its words and
its more specific type), the current states move to what talos observes in the new world, and the
bodies of the HCG's world that the scene lacks are removed: deleted with their states when nothing
else refers to them, otherwise kept with no current state (plans of the past refer to them).
"""

from __future__ import annotations

from dataclasses import dataclass

import msgspec

from logos_shared import records
from logos_shared.bus import Bus
from logos_shared.graph import GraphChange, RelRecord
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import talos
from logos_shared.records import EntityView
from logos_shared.records.entities import CONCEPT, IS_A
from logos_shared.records.facts import HAS_STATE

POSE = "Pose"
"""Poses (the gripper's home, "elsewhere") belong to every world: a scene never removes them."""
OWN_LINKS = (IS_A, HAS_STATE)
"""The links of an entity that go with it when it is removed."""


@dataclass(frozen=True)
class SceneCommit:
    reply: hcg.Committed | hcg.Rejected
    added: tuple[str, ...]
    updated: tuple[str, ...]
    removed: tuple[str, ...]
    kept: tuple[str, ...]
    """Bodies not in the scene that plans refer to: kept, without a current state."""


def _placed(view: EntityView, old: EntityView | None) -> EntityView:
    """The scene's view of a body with the uuid, words and type of the entity of its name, if any."""
    if old is None:
        return msgspec.structs.replace(view, uuid=records.new_id())
    kind = old.kind if old.kind is not None and old.is_a(view.kind or "") else view.kind
    return msgspec.structs.replace(view, uuid=old.uuid, kind=kind, description=old.description,
                                   synonyms=old.synonyms)


def _removal(bus: Bus, entity: EntityView) -> GraphChange | None:
    """Deleting an entity with its states and links, or None when anything else refers to them."""
    hood = bus.call(hcg.GET_NEIGHBOURHOOD, hcg.GetNeighbourhood(uuid=entity.uuid, depth=2))
    own = [r for r in hood.rels if entity.uuid in (r.start, r.end)]
    if any(r.start != entity.uuid or r.type not in OWN_LINKS for r in own):
        return None
    states = {r.end for r in own if r.type == HAS_STATE}
    for rel in hood.rels:
        if (rel.start in states or rel.end in states) and rel.start != entity.uuid:
            return None
    touching = [r for r in hood.rels if {r.start, r.end} & (states | {entity.uuid})]
    return GraphChange(delete_nodes=(entity.uuid, *sorted(states)), delete_rels=tuple(touching))


def scene_change(bus: Bus, loaded: talos.Observation) -> tuple[GraphChange, dict[str, tuple[str, ...]]]:
    """The change that makes the HCG's world the loaded scene, and the names added, updated, removed, kept."""
    graph = bus.call(hcg.GET_ENTITIES, hcg.GetEntities())
    world = {e.name: e for e in records.entities(graph.nodes, graph.rels) if not e.scope}
    concepts = records.uuids_by_name(bus.call(hcg.GET_CONCEPTS, hcg.GetConcepts()).nodes, CONCEPT)
    nodes, rels, drop_rels = [], [], []
    placed = [_placed(view, world.get(view.name)) for view in loaded.entities]
    for view in placed:
        node, is_a = records.entity_records(view, concepts)
        nodes.append(node)
        rels.extend(is_a)
        old = world.get(view.name)
        if old is not None and old.kind not in (None, view.kind):
            drop_rels.append(RelRecord(IS_A, old.uuid, concepts[old.kind]))
    names = {v.name for v in placed}
    gone = [e for e in world.values() if e.name not in names and not e.is_a(POSE)]
    uuids = {e.name: e.uuid for e in world.values()} | {v.name: v.uuid for v in placed}
    before = bus.call(hcg.GET_CURRENT_STATE, hcg.GetCurrentState()).facts
    move = records.state_move(before, loaded.state.facts, uuids)
    removed, kept, deletions = [], [], []
    for entity in gone:
        removal = _removal(bus, entity)
        if removal is None:
            kept.append(entity.name)
        else:
            removed.append(entity.name)
            deletions.append(removal)
    deleted = {u for d in deletions for u in d.delete_nodes}
    change = GraphChange(
        upsert_nodes=tuple(nodes) + tuple(n for n in move.upsert_nodes if n.uuid not in deleted),
        upsert_rels=tuple(rels) + tuple(r for r in move.upsert_rels if not {r.start, r.end} & deleted),
        delete_nodes=tuple(u for d in deletions for u in d.delete_nodes),
        delete_rels=tuple(drop_rels) + tuple(r for d in deletions for r in d.delete_rels),
    )
    summary = {"added": tuple(v.name for v in placed if v.name not in world),
               "updated": tuple(v.name for v in placed if v.name in world),
               "removed": tuple(removed), "kept": tuple(kept)}
    return change, summary


def commit_scene(bus: Bus, loaded: talos.Observation, reason: str) -> SceneCommit:
    """Commit the loaded scene's entities and states to the HCG (validated; all or nothing)."""
    change, summary = scene_change(bus, loaded)
    reply = bus.call(hcg.COMMIT, hcg.Commit(change=change, reason=reason), timeout=60)
    return SceneCommit(reply=reply, **summary)


def commit_observed_state(bus: Bus, loaded: talos.Observation, reason: str) -> hcg.Committed | hcg.Rejected | None:
    """Make what talos observes in a world just built the HCG's current state (the facts of an earlier
    episode stop being current); None when the HCG says so already."""
    graph = bus.call(hcg.GET_ENTITIES, hcg.GetEntities())
    uuids = {e.name: e.uuid for e in records.entities(graph.nodes, graph.rels) if not e.scope}
    before = bus.call(hcg.GET_CURRENT_STATE, hcg.GetCurrentState()).facts
    move = records.state_move(before, loaded.state.facts, uuids)
    if move.is_empty:
        return None
    return bus.call(hcg.COMMIT, hcg.Commit(change=move, reason=reason), timeout=60)
