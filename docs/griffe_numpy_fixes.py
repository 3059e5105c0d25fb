"""Griffe extension: read the project's numpy-style docstrings the way their authors meant them.

Applied at docs build time only (the source is not changed):

* ``Example`` / ``-------`` is read as the numpy ``Examples`` section, so ``>>>`` lines render as
  code (griffe knows only the plural);
* a paragraph of prose after the entries of a ``Parameters`` or ``Attributes`` section (an
  unindented line after a blank line that is not ``name``, ``name:`` or ``name : type``) starts a
  ``Notes`` section instead of being read as a parameter called by its first word;
* Sphinx roles (``:class:`X```, ``:func:`~a.b```) become plain code spans, and ``.. math::``
  blocks become ``$$ ... $$`` display math (rendered by MathJax through pymdownx.arithmatex).
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ITEM_SECTIONS = {"parameters", "other parameters", "attributes"}
ITEM_LINE = re.compile(r"^\*{0,2}[_A-Za-z][_A-Za-z0-9]*(,\s*\*{0,2}[_A-Za-z][_A-Za-z0-9]*)*\s*(:.*)?$")
ROLE = re.compile(r":(?:py:)?(?:class|mod|func|meth|attr|data|obj|exc|const):`~?([^`]+)`")


def _is_dash_line(line: str) -> bool:
    return bool(line.strip()) and set(line.strip()) == {"-"}


def _math_blocks(lines: list[str]) -> list[str]:
    """Turn each reST ``.. math::`` directive (and its indented continuation) into ``$$ ... $$``."""
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.lstrip()
        if not stripped.startswith(".. math::"):
            out.append(line)
            i += 1
            continue
        indent = line[: len(line) - len(stripped)]
        body = [stripped[len(".. math::") :].strip()]
        i += 1
        while i < len(lines) and lines[i].strip() and len(lines[i]) - len(lines[i].lstrip()) > len(indent):
            body.append(lines[i].strip())
            i += 1
        tex = "\n".join(b for b in body if b)
        if "&=" in tex:
            tex = "\\begin{aligned}\n" + tex + "\n\\end{aligned}"
        out += [indent + "$$"] + [indent + t for t in tex.split("\n")] + [indent + "$$"]
    return out


def normalize(text: str) -> str:
    """Return the docstring ``text`` with the fixes above applied."""
    text = ROLE.sub(lambda m: f"`{m.group(1).split('.')[-1] if m.group(0).count('~') else m.group(1)}`", text)
    lines = _math_blocks(text.split("\n"))
    out: list[str] = []
    section = None
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() and _is_dash_line(nxt):  # a section header
            title = line.strip()
            if title.lower() == "example":
                title = "Examples"
            section = title.lower()
            out += [title, "-" * len(title)]
            i += 2
            continue
        if (
            section in ITEM_SECTIONS
            and line.strip()
            and not line.startswith(" ")
            and out
            and not out[-1].strip()
            and not ITEM_LINE.match(line)
        ):
            out += ["Notes", "-----"]
            section = "notes"
        out.append(line)
        i += 1
    return "\n".join(out)


class NumpyFixes(griffe.Extension):
    """Rewrite each object's docstring with :func:`normalize` before it is parsed."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = normalize(obj.docstring.value)
