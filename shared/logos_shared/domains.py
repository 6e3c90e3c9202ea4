"""Domains as folders: ``ontology/domains/<name>/``.

A domain folder holds

- ``domain.toml``: its ``name``, a one-line ``description`` and the domains it ``imports``;
- its knowledge in Turtle: the taxonomy (Concepts) and the process schemas (``*.ttl``), which the
  domains that import it get as well;
- ``scene.ttl``: its default scene (entities and the initial state), which is not imported;
- ``words.toml``: how the domain is said in English (type words, multi-word expressions, how each
  predicate reads, and the goal templates a request can ask for), merged with the words of its imports.

`resolve` finds a domain by name or path and checks its imports; `DomainFolder.turtle_files` lists the
Turtle a load reads (imports first); `domain_words` reads and checks the words. Errors are
`DomainError`, naming the file and the item.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import msgspec

MANIFEST = "domain.toml"
SCENE_FILE = "scene.ttl"
WORDS_FILE = "words.toml"


class DomainError(ValueError):
    """A domain folder is missing, malformed or inconsistent; the message names the file and the item."""

    def __init__(self, message: str, *, file: Path | str | None = None, item: str = "") -> None:
        super().__init__(f"{file}: {message}" if file is not None else message)
        self.file = str(file) if file is not None else ""
        self.item = item


def domains_dir() -> Path:
    """The folder that holds every domain (``<ontology>/domains``)."""
    from logos_shared.ontology import default_ontology_dir

    return default_ontology_dir() / "domains"


class Manifest(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    name: str
    description: str = ""
    imports: tuple[str, ...] = ()


@dataclass(frozen=True)
class DomainFolder:
    """A domain folder and, resolved, the folders of everything it imports (imports first, once each)."""

    name: str
    path: Path
    description: str
    imports: tuple[DomainFolder, ...]

    def lineage(self) -> tuple[DomainFolder, ...]:
        """The imported domains, transitively, then this one; each domain once."""
        out: list[DomainFolder] = []
        for imp in self.imports:
            for d in imp.lineage():
                if d.name not in {o.name for o in out}:
                    out.append(d)
        return (*out, self)

    def knowledge_files(self) -> tuple[Path, ...]:
        """This folder's own Turtle files other than its scene, sorted."""
        return tuple(sorted(p for p in self.path.glob("*.ttl") if p.name != SCENE_FILE))

    def turtle_files(self) -> tuple[Path, ...]:
        """What loading this domain reads: the knowledge of its lineage, then its own scene."""
        files = [f for d in self.lineage() for f in d.knowledge_files()]
        scene = self.path / SCENE_FILE
        if scene.exists():
            files.append(scene)
        return tuple(files)

    @property
    def scene_file(self) -> Path | None:
        scene = self.path / SCENE_FILE
        return scene if scene.exists() else None


def domain_names() -> tuple[str, ...]:
    """Names of the domains in the ontology folder (folders with a ``domain.toml``), sorted."""
    root = domains_dir()
    return tuple(sorted(p.name for p in root.iterdir() if (p / MANIFEST).is_file())) if root.is_dir() else ()


def resolve(domain: str | Path, _seen: tuple[str, ...] = ()) -> DomainFolder:
    """The domain folder of a name (``pick_and_place``) or a path to a folder, its imports resolved."""
    path = Path(domain)
    if not (isinstance(domain, Path) or "/" in str(domain)):
        path = domains_dir() / str(domain)
    manifest_path = path / MANIFEST
    if not manifest_path.is_file():
        known = ", ".join(domain_names()) or "none"
        raise DomainError(f"no domain here (no {MANIFEST}); known domains: {known}", file=path, item=str(domain))
    try:
        manifest = msgspec.convert(tomllib.loads(manifest_path.read_text()), Manifest)
    except (tomllib.TOMLDecodeError, msgspec.ValidationError) as exc:
        raise DomainError(f"malformed manifest: {exc}", file=manifest_path) from exc
    if manifest.name != path.name:
        raise DomainError(f"name {manifest.name!r} differs from the folder's name {path.name!r}",
                          file=manifest_path, item="name")
    if manifest.name in _seen:
        raise DomainError(f"imports form a cycle: {' -> '.join((*_seen, manifest.name))}",
                          file=manifest_path, item="imports")
    imports = []
    for name in manifest.imports:
        try:
            imports.append(resolve(path.parent / name, (*_seen, manifest.name)))
        except DomainError as exc:
            if exc.item == "imports":
                raise
            raise DomainError(f"imports {name!r}, which is not a domain next to it",
                              file=manifest_path, item="imports") from exc
    return DomainFolder(manifest.name, path, manifest.description, tuple(imports))


# ------------------------------------------------------------------------------------------------
# Words
# ------------------------------------------------------------------------------------------------
Position = Literal["object", "destination", "any"]


class RoleWords(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A role of a goal template: which entities fill it and where its words sit in a request."""

    name: str
    type: str
    """The Concept an entity must be (or descend from) to fill the role."""
    position: Position = "object"
    """Before any preposition (the thing acted on), after one of the template's prepositions, or anywhere."""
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


class GoalWords(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A goal template: a predicate, the roles that fill its arguments, and the words that cue it."""

    name: str
    predicate: str
    roles: tuple[RoleWords, ...]
    args: tuple[str, ...]
    """Role names, in the order of the predicate's arguments."""
    prepositions: tuple[str, ...] = ()
    cues: tuple[str, ...] = ()
    strong_cues: tuple[str, ...] = ()
    """Words that alone decide it (``trash``, ``gone``) and license a default destination."""
    descriptions: tuple[str, ...] = ()
    """English descriptions the embedding model compares a request with."""
    summary: str = ""
    """How the goal reads in English, over role names: ``{object} in {container}``."""
    question: str = "Where should I put {objects}?"
    """What to ask when the destination is missing."""
    plural_roles: tuple[str, ...] = ("object",)
    """Roles that may name several entities (each gives one fact)."""


class PredicateWords(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """How a predicate is said: what a step does to make it true, and the state itself (``{0}``: args)."""

    achieves: str
    state: str
    negated: str = ""
    """The state when false (``{0} is closed``); empty: ``not`` before the state."""


class Phrase(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A multi-word expression rewritten to one token before tokenising (a regular expression)."""

    pattern: str
    token: str


class Words(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The words of one domain, or of several merged."""

    types: dict[str, tuple[str, ...]] = {}
    """Concept name -> everyday words for it, beyond the Concept's name and synonyms."""
    phrases: tuple[Phrase, ...] = ()
    predicates: dict[str, PredicateWords] = {}
    goals: tuple[GoalWords, ...] = ()

    def merged(self, other: Words) -> Words:
        """These words with ``other``'s added (other's entries win on a name both have)."""
        types = dict(self.types)
        for concept, words in other.types.items():
            types[concept] = tuple(dict.fromkeys(types.get(concept, ()) + words))
        names = {g.name for g in other.goals}
        patterns = {p.pattern for p in other.phrases}
        return Words(
            types=types,
            phrases=tuple(p for p in self.phrases if p.pattern not in patterns) + other.phrases,
            predicates={**self.predicates, **other.predicates},
            goals=tuple(g for g in self.goals if g.name not in names) + other.goals,
        )


def _check_words(words: Words, file: Path) -> None:
    import re

    for phrase in words.phrases:
        try:
            re.compile(phrase.pattern)
        except re.error as exc:
            raise DomainError(f"phrase {phrase.pattern!r} is not a regular expression: {exc}",
                              file=file, item=phrase.pattern) from exc
    for pred, said in words.predicates.items():
        if said.achieves.count("{") != said.state.count("{"):
            raise DomainError(f"predicate {pred!r}: 'achieves' and 'state' name different numbers of arguments",
                              file=file, item=pred)
    for goal in words.goals:
        roles = {r.name for r in goal.roles}
        missing = [a for a in (*goal.args, *goal.plural_roles) if a not in roles]
        if missing:
            raise DomainError(f"goal {goal.name!r} names roles it does not have: {', '.join(missing)}",
                              file=file, item=goal.name)


def folder_words(folder: DomainFolder) -> Words:
    """The words of one folder (its own ``words.toml``; none: no words)."""
    file = folder.path / WORDS_FILE
    if not file.is_file():
        return Words()
    try:
        words = msgspec.convert(tomllib.loads(file.read_text()), Words)
    except (tomllib.TOMLDecodeError, msgspec.ValidationError) as exc:
        raise DomainError(f"malformed words: {exc}", file=file) from exc
    _check_words(words, file)
    return words


def domain_words(domains: tuple[str, ...] | None = None) -> Words:
    """The words of these domains (default: every domain of the ontology folder), imports first."""
    merged = Words()
    seen: set[str] = set()
    for name in domains if domains is not None else domain_names():
        for folder in resolve(name).lineage():
            if folder.name not in seen:
                seen.add(folder.name)
                merged = merged.merged(folder_words(folder))
    return merged
