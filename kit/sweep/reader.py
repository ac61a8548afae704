"""Reading a sweep file: plain YAML data and the line of every field.

:func:`read` parses with :class:`kit.scenario.Loader` (PyYAML's safe loader:
a tag that would build a Python object is refused before anything is built)
and records the line of each field path (``axes.model.omega[1]``);
:class:`Problems` collects the messages ``file:line: field: problem``.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from kit.errors import KitError
from kit.scenario.read import Kind
from kit.scenario.read import read as read_yaml

__all__ = ["read", "Problems", "MAX_FILE_BYTES", "SWEEP"]

#: Largest sweep file read, bytes.
MAX_FILE_BYTES = 1_000_000

#: A sweep file, for the scenario reader's checks and messages.
SWEEP = Kind(
    "sweep file",
    "a sweep file is a mapping (scenario:, seeds:, axes:, ...)",
    MAX_FILE_BYTES,
    "kit.sweep.reader.MAX_FILE_BYTES",
)


def read(path: Path) -> tuple[dict[str, Any], dict[str, int]]:
    """(data, lines) of a sweep file; lines maps field paths to line numbers.

    The one YAML reading path of the kit (:func:`kit.scenario.read.read`):
    regular files only, at most :data:`MAX_FILE_BYTES`, plain-data tags only,
    every problem as ``file:line: field: problem``.
    """
    return read_yaml(path, str(path), SWEEP)


class Problems:
    """Collects messages ``file:line: field: problem``."""

    def __init__(self, source: str, lines: dict[str, int]) -> None:
        self.source, self.lines = source, lines
        self.items: list[str] = []

    def where(self, path: str) -> str:
        p = path
        while p and p not in self.lines:
            p = (
                re.sub(r"(\[\d+\]|\.[^.\[\]]*)$", "", p)
                if re.search(r"[.\[]", p)
                else ""
            )
        line = self.lines.get(p)
        return f"{self.source}:{line}" if line else self.source

    def add(self, path: str, message: str) -> None:
        text = f"{self.where(path)}: {path}: {message}" if path else message
        if text not in self.items:
            self.items.append(text)

    def catch(self, path: str, fn: Callable[..., Any], *args: Any) -> Any:
        try:
            return fn(*args)
        except KitError as err:
            msg = str(err)
            self.add(
                path, msg.removeprefix(f"{path}: ") if msg.startswith(path) else msg
            )
            return None

    def raise_if_any(self) -> None:
        if len(self.items) == 1:
            raise KitError(self.items[0])
        if self.items:
            listed = "\n".join(f"  - {p}" for p in self.items)
            raise KitError(f"{self.source}: {len(self.items)} problems:\n{listed}")
