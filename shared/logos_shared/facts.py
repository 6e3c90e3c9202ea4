"""Ground facts and state templates, the atoms every service speaks in.

A `Fact` is a predicate over entity names, e.g. ``in(red_block, target_bin)``. The same type is a
*template* when some arguments are parameters (names starting with ``?``), e.g. ``holding(?g, ?b)``.
"""

from __future__ import annotations

import re

import msgspec

_FACT_TEXT = re.compile(r"^\s*(?P<pred>[A-Za-z_][\w-]*)\s*\((?P<args>[^()]*)\)\s*$")


class Fact(msgspec.Struct, frozen=True, order=True):
    """A predicate applied to arguments (entity names or ``?parameters``)."""

    predicate: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.predicate}({', '.join(self.args)})"

    @property
    def is_ground(self) -> bool:
        """True when no argument is a parameter."""
        return not any(a.startswith("?") for a in self.args)

    def substitute(self, binding: dict[str, str]) -> Fact:
        """Replace parameters by the entities they are bound to."""
        return Fact(self.predicate, tuple(binding.get(a, a) for a in self.args))

    @classmethod
    def parse(cls, text: str) -> Fact:
        """Read ``pred(a, b)`` (or a bare ``pred``); raises ValueError on anything else."""
        text = text.strip()
        if re.fullmatch(r"[A-Za-z_][\w-]*", text):
            return cls(text, ())
        match = _FACT_TEXT.match(text)
        if match is None:
            raise ValueError(f"not a fact: {text!r} (expected 'predicate(arg, ...)')")
        args = tuple(a.strip() for a in match["args"].split(",") if a.strip())
        return cls(match["pred"], args)
