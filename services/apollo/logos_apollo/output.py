"""How apollo talks to people and to scripts: rich tables on a terminal, JSON with ``--json``."""

from __future__ import annotations

import sys
from typing import Any

import msgspec
from rich.console import Console
from rich.table import Table


class Output:
    """Renders results either for humans (rich, colour only on a terminal) or as JSON lines."""

    def __init__(self, json_mode: bool) -> None:
        self.json_mode = json_mode
        self.console = Console(highlight=False, soft_wrap=True)
        self.err = Console(stderr=True, highlight=False, soft_wrap=True)

    def data(self, value: Any) -> None:
        """Emit a machine-readable result (only in JSON mode)."""
        if self.json_mode:
            sys.stdout.write(msgspec.json.encode(value).decode() + "\n")
            sys.stdout.flush()

    def say(self, text: str) -> None:
        if not self.json_mode:
            self.console.print(text)

    def table(self, title: str, columns: list[str], rows: list[list[str]]) -> None:
        if self.json_mode:
            return
        table = Table(title=title, title_justify="left")
        for col in columns:
            table.add_column(col)
        for row in rows:
            table.add_row(*row)
        self.console.print(table)

    def error(self, message: str) -> None:
        if self.json_mode:
            sys.stdout.write(msgspec.json.encode({"error": message}).decode() + "\n")
        else:
            self.err.print(f"[bold red]error:[/] {message}")
