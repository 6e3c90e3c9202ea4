"""How apollo talks to people and to scripts: aligned text on a terminal, JSON with ``--json``.

With ``--json`` a command writes exactly one JSON document to standard output: its result, or a
`CommandError`. A command with live progress (``goal``, ``plan``, ``demo``) writes JSON lines
instead: each line one typed message as it arrives (its ``type`` tag names it), the last one a
``"type": "result"`` line (`logos_apollo.results.GoalResult`).
"""

from __future__ import annotations

import sys
from typing import Any

import msgspec
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from logos_apollo.results import CommandError


class Output:
    """Renders results either for humans (rich, colour only on a terminal) or as JSON."""

    def __init__(self, json_mode: bool) -> None:
        self.json_mode = json_mode
        self.console = Console(highlight=False, soft_wrap=True)
        self.err = Console(stderr=True, highlight=False, soft_wrap=True)
        self.documents = 0
        """JSON documents (or lines) written so far."""

    def _write(self, value: Any) -> None:
        sys.stdout.write(msgspec.json.encode(value).decode() + "\n")
        sys.stdout.flush()
        self.documents += 1

    def data(self, value: Any) -> None:
        """The command's one machine-readable result (only in JSON mode)."""
        if self.json_mode:
            self._write(value)

    def event(self, message: msgspec.Struct) -> None:
        """One typed message of live progress, as a JSON line (only in JSON mode)."""
        if self.json_mode:
            self._write(message)

    def say(self, text: str) -> None:
        """A line for people (rich markup); nothing in JSON mode."""
        if not self.json_mode:
            self.console.print(text)

    def plain(self, text: str) -> str:
        """``text`` with rich's markup characters escaped, for names and values from elsewhere."""
        return escape(text)

    def note(self, text: str) -> None:
        """A remark for people on standard error (a warning that is not the command's failure)."""
        if not self.json_mode:
            self.err.print(f"[yellow]note:[/] {text}")

    def aside(self, text: str) -> None:
        """A line for people on standard error (rich markup): why a command stops short, not an error."""
        if not self.json_mode:
            self.err.print(text)

    def table(self, title: str, columns: list[str], rows: list[list[str]], *, right: tuple[str, ...] = ()) -> None:
        """An aligned table; columns named in ``right`` (numbers) are right-aligned."""
        if self.json_mode:
            return
        table = Table(title=title, title_justify="left")
        for col in columns:
            table.add_column(col, justify="right" if col in right else "left")
        for row in rows:
            table.add_row(*row)
        self.console.print(table)

    def error(self, message: str, code: str = "failed", **detail: Any) -> None:
        """The command failed: one line on standard error, or the `CommandError` document."""
        if self.json_mode:
            self._write(CommandError(code=code, message=message, detail=detail))
        else:
            self.err.print(f"[bold red]error:[/] {escape(message)}")
