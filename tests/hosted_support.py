"""Objects for `ProcessHosted` tests: importable by the child process (the tests' folder is on its path)."""

from __future__ import annotations

import os
from pathlib import Path


class Tally:
    """Adds numbers; can fail, or kill its own process, on request; notes its close in a file."""

    def __init__(self, closed_flag: str | None = None, fail: bool = False) -> None:
        if fail:
            raise ValueError("Tally: told to fail")
        self.total = 0.0
        self.closed_flag = closed_flag

    def add(self, x: float) -> float:
        self.total += x
        return self.total

    def divide(self, x: float) -> float:
        return self.total / x

    def pid(self) -> int:
        return os.getpid()

    def die(self) -> None:
        os._exit(3)

    def close(self) -> None:
        if self.closed_flag:
            Path(self.closed_flag).write_text("closed")
