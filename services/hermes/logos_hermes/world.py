"""Hermes's picture of the world: the entities, concepts and domain model it grounds words against.

Built from HCG records (``GET_ENTITIES`` nodes and IS_A relationships, plus Concept nodes) and the
planner's `DomainModel` (type tree, schemas, current facts); no transport here.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field

from logos_shared import records
from logos_shared.domain import DomainModel
from logos_shared.domains import Words, domain_words
from logos_shared.facts import Fact
from logos_shared.graph import NodeRecord, RelRecord

from logos_hermes import lexicon


@dataclass(frozen=True)
class EntityInfo:
    name: str
    type: str
    ancestors: tuple[str, ...]
    """The type and every type above it (``Block, Place, Object``)."""
    colour: str = ""
    """Canonical colour (``dark grey`` for ``dark_grey``), empty when unknown."""
    description: str = ""
    x: float | None = None
    words: tuple[str, ...] = ()
    """The words of the name (``target``, ``bin``)."""

    @property
    def phrase(self) -> str:
        """How the entity reads in English: ``the red block``, ``the home pose``."""
        words = " ".join(self.words)
        if self.type == "Pose" and "pose" not in self.words:
            return f"the {words} pose"
        return f"the {words}"

    def is_a(self, concept: str) -> bool:
        return concept in self.ancestors


@dataclass(frozen=True)
class ConceptInfo:
    name: str
    parent: str | None = None
    synonyms: tuple[str, ...] = ()
    description: str = ""


@dataclass(frozen=True)
class TypeSense:
    """One reading of a type word: the Concept it names and how (its name, its synonym, the domain's type words)."""

    concept: str
    how: str
    score: float
    detail: str = ""


@dataclass
class World:
    entities: dict[str, EntityInfo]
    concepts: dict[str, ConceptInfo]
    model: DomainModel | None = None
    revision: str = ""
    words: Words = field(default_factory=Words)
    """The domain's words: type words, expressions, predicate phrasings, goal templates."""
    _children: dict[str, set[str]] = field(default_factory=dict, repr=False)
    _type_words: dict[str, list[TypeSense]] = field(default_factory=dict, repr=False)
    _name_words: dict[str, list[str]] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        children: dict[str, set[str]] = defaultdict(set)
        for c in self.concepts.values():
            if c.parent:
                children[c.parent].add(c.name)
        self._children = dict(children)
        words: dict[str, list[TypeSense]] = defaultdict(list)

        def add(word: str, sense: TypeSense) -> None:
            word = word.lower()
            if all(s.concept != sense.concept for s in words[word]):
                words[word].append(sense)

        for c in self.concepts.values():
            add(c.name, TypeSense(c.name, "type", 1.0, f"{c.name.lower()} is the Concept {c.name}"))
            for syn in c.synonyms:
                add(syn, TypeSense(c.name, "synonym", 0.95, f"{syn} is a synonym of {c.name}"))
        for t, type_words in self.words.types.items():
            if t in self.concepts:
                for word in type_words:
                    add(word, TypeSense(t, "synonym", 0.85, f"{word} means {t}"))
        self._type_words = dict(words)
        names: dict[str, list[str]] = defaultdict(list)
        for e in self.entities.values():
            for w in e.words:
                names[w].append(e.name)
        self._name_words = dict(names)

    # construction ------------------------------------------------------------------------------
    @classmethod
    def from_records(cls, nodes: Iterable[NodeRecord], rels: Iterable[RelRecord],
                     model: DomainModel | None = None, revision: str = "", words: Words | None = None) -> World:
        """Entities and Concepts from HCG records (IS_A gives types and the tree); the model adds
        types the records lack and the schemas and facts; ``words`` default to every domain's words."""
        nodes, rels = list(nodes), list(rels)
        concepts: dict[str, ConceptInfo] = {
            c.name: ConceptInfo(c.name, c.parent, tuple(s.lower() for s in c.synonyms), c.description)
            for c in records.concepts(nodes, rels) if c.name
        }
        if model is not None:
            for t in model.types:
                if t.name not in concepts:
                    concepts[t.name] = ConceptInfo(t.name, t.parent)
                elif concepts[t.name].parent is None and t.parent:
                    c = concepts[t.name]
                    concepts[t.name] = ConceptInfo(c.name, t.parent, c.synonyms, c.description)
        model_types = {e.name: e.type for e in model.entities} if model is not None else {}
        entities: dict[str, EntityInfo] = {}
        for e in records.entities(nodes, rels):
            if not e.name:
                continue
            kind = model_types.get(e.name) or e.kind or "Object"
            ancestors = [kind]
            while (p := concepts.get(ancestors[-1])) is not None and p.parent and p.parent not in ancestors:
                ancestors.append(p.parent)
            colour = (e.colour or "").lower().replace("_", " ")
            colour = lexicon.COLOUR_OF.get(colour, (colour, False))[0]
            entities[e.name] = EntityInfo(
                name=e.name, type=kind, ancestors=tuple(ancestors), colour=colour, description=e.description,
                x=e.position[0], words=tuple(w for w in e.name.lower().replace("-", "_").split("_") if w),
            )
        return cls(entities=entities, concepts=concepts, model=model, revision=revision,
                   words=words if words is not None else domain_words())

    # types -------------------------------------------------------------------------------------
    def descendants(self, concept: str) -> set[str]:
        out, todo = {concept}, [concept]
        while todo:
            for child in self._children.get(todo.pop(), ()):
                if child not in out:
                    out.add(child)
                    todo.append(child)
        return out

    def is_a(self, kind: str, ancestor: str) -> bool:
        seen = set()
        while kind and kind not in seen:
            if kind == ancestor:
                return True
            seen.add(kind)
            c = self.concepts.get(kind)
            kind = c.parent if c else None
        return False

    def type_senses(self, word: str) -> list[TypeSense]:
        """The Concepts a word names (by name, synonym or the domain's type words), best first; plurals too."""
        senses = self._type_words.get(word) or self._type_words.get(lexicon.singular(word)) or []
        return sorted(senses, key=lambda s: -s.score)

    def name_entities(self, word: str) -> list[str]:
        """Entities whose name contains the word, or is the word (``red_block``, ``target``)."""
        if word in self.entities:
            return [word]
        return list(self._name_words.get(word, ()))

    def of_type(self, concept: str) -> list[EntityInfo]:
        return [e for e in self.entities.values() if e.is_a(concept)]

    def known_colours(self) -> set[str]:
        return {e.colour for e in self.entities.values() if e.colour}

    # the domain --------------------------------------------------------------------------------
    @property
    def facts(self) -> frozenset[Fact]:
        return frozenset(self.model.facts) if self.model is not None else frozenset()

    def _templates(self, which: str):
        if self.model is None:
            return
        for schema in self.model.schemas:
            types = {p.name: p.type for p in schema.parameters}
            groups = {"causes": schema.causes,
                      "any": schema.requires + schema.requires_not + schema.causes + schema.deletes}[which]
            for template in groups:
                yield template, types

    def _accepts(self, template: Fact, types: dict[str, str], arg_types: tuple[str, ...]) -> bool:
        if len(template.args) != len(arg_types):
            return False
        for arg, kind in zip(template.args, arg_types):
            wanted = types.get(arg)
            if wanted is None:  # a constant entity name
                entity = self.entities.get(arg)
                if entity is None or entity.type != kind:
                    return False
            elif not self.is_a(kind, wanted):
                return False
        return True

    def supports(self, predicate: str, arg_types: tuple[str, ...]) -> bool:
        """The domain can state ``predicate`` over entities of these types: some schema uses the
        predicate with parameters those types fit. True when no domain model is known."""
        if self.model is None:
            return True
        return any(t.predicate == predicate and self._accepts(t, types, arg_types)
                   for t, types in self._templates("any"))

    def achievable(self, fact: Fact) -> bool:
        """Some schema makes the fact true, or it holds now."""
        if self.model is None or fact in self.facts:
            return True
        kinds = tuple(self.entities[a].type if a in self.entities else "Object" for a in fact.args)
        return any(t.predicate == fact.predicate and self._accepts(t, types, kinds)
                   for t, types in self._templates("causes"))
