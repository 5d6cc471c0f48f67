"""The documents' code snippets, for the tests that run them.

A snippet is a fenced code block whose info string names it: ```` ```python snippet:ground-station ````
(the language first, so it renders as usual). Every fenced block of the README must be named, and
every name must be run by a test (``test_readme.py`` checks both), so no example in the README goes
untested. :func:`snippet` returns a block's code; :func:`workdir` makes a directory laid out as the
repository root for the shell snippets (``.venv`` and ``config`` linked), so they run as written.
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = (ROOT / "README.md", ROOT / "docs" / "ros.md")
"""The documents whose named snippets the tests run."""

_FENCE = re.compile(r"^(?P<indent> *)```(?P<info>[^\n`]*)\n(?P<code>.*?)^(?P=indent)```[ \t]*$", re.S | re.M)


@dataclass(frozen=True)
class Snippet:
    name: str  # "" for a block without a name
    language: str
    code: str
    document: Path


def blocks(path: Path) -> list[Snippet]:
    """Every fenced block of ``path``, named or not, its code de-indented as the reader copies it."""
    found = []
    for match in _FENCE.finditer(path.read_text()):
        words = match["info"].split()
        language = words[0] if words else ""
        names = [w.split(":", 1)[1] for w in words[1:] if w.startswith("snippet:")]
        indent = len(match["indent"])
        code = "".join(line[indent:] if line.startswith(" " * indent) else line
                       for line in match["code"].splitlines(keepends=True))
        found.append(Snippet(names[0] if names else "", language, code, path))
    return found


def snippets() -> dict[str, Snippet]:
    """The named snippets of every document in :data:`DOCUMENTS`, by name."""
    return {block.name: block for path in DOCUMENTS for block in blocks(path) if block.name}


def snippet(name: str) -> str:
    """The code of the snippet ``name`` (KeyError if no document has it)."""
    return snippets()[name].code


def workdir(directory: Path) -> Path:
    """``directory`` laid out as the repository root: ``.venv`` (this interpreter's venv) and ``config`` linked."""
    venv = Path(sys.executable).parent.parent  # not resolved: .venv/bin/python is a link to the system's
    for name, target in ((".venv", venv), ("config", ROOT / "config")):
        link = directory / name
        if not link.exists():
            link.symlink_to(target, target_is_directory=True)
    return directory
