"""Driving a command through a pseudo-terminal, as a person at a keyboard would."""

from __future__ import annotations

import os
import pty
import select
import subprocess
import time


class Terminal:
    """A process whose stdin, stdout and stderr are one pty; `expect` reads until a text appears."""

    def __init__(self, args: list[str], env: dict[str, str]) -> None:
        self._master, slave = pty.openpty()
        self.proc = subprocess.Popen(args, stdin=slave, stdout=slave, stderr=slave, env=env, close_fds=True)
        os.close(slave)
        self.output = ""

    def _read(self, until: float) -> bool:
        ready, _, _ = select.select([self._master], [], [], max(0.0, until - time.monotonic()))
        if not ready:
            return False
        try:
            chunk = os.read(self._master, 4096)
        except OSError:  # the other end closed: the process exited
            return False
        self.output += chunk.decode(errors="replace")
        return bool(chunk)

    def expect(self, text: str, deadline: float = 300.0) -> None:
        until = time.monotonic() + deadline
        while text not in self.output:
            if not self._read(until):
                raise AssertionError(f"{text!r} did not appear; the terminal shows:\n{self.output}")

    def type(self, line: str) -> None:
        os.write(self._master, (line + "\n").encode())

    def finish(self, deadline: float = 300.0) -> int:
        """Read to the end and return the exit status."""
        until = time.monotonic() + deadline
        while self._read(until):
            pass
        code = self.proc.wait(max(1.0, until - time.monotonic()))
        os.close(self._master)
        return code
