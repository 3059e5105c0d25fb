"""Griffe extension: read the project's numpy-style docstrings the way their authors meant them.

Applied at docs build time only (the source is not changed):

* ``Example`` / ``-------`` is read as the numpy ``Examples`` section, so ``>>>`` lines render as
  code (griffe knows only the plural);
* a paragraph of prose after the entries of a ``Parameters`` or ``Attributes`` section (an
  unindented line after a blank line that is not ``name``, ``name:`` or ``name : type``) starts a
  ``Notes`` section instead of being read as a parameter called by its first word;
* Sphinx roles (``:class:`X```, ``:func:`~a.b```) become plain code spans, and ``.. math::``
  blocks become ``$$ ... $$`` display math (rendered by MathJax through pymdownx.arithmatex);
* reST literal blocks (a paragraph ending in ``::``, then an indented block) become fenced code blocks, the
  ``::`` a colon (or nothing, after a space or on a line of its own);
* reST simple tables (``====  ====`` borders) become Markdown tables: a line whose first cell is
  empty, or whose row above left a code span open in its first cell, continues that row, and a
  cell that runs past its column's border keeps its word whole.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ITEM_SECTIONS = {"parameters", "other parameters", "attributes"}
ITEM_LINE = re.compile(r"^\*{0,2}[_A-Za-z][_A-Za-z0-9]*(,\s*\*{0,2}[_A-Za-z][_A-Za-z0-9]*)*\s*(:.*)?$")
ROLE = re.compile(r":(?:py:)?(?:class|mod|func|meth|attr|data|obj|exc|const):`~?([^`]+)`")


BORDER = re.compile(r"^(\s*)=+(\s+=+)+\s*$")


def _columns(border: str) -> list[int]:
    """The start of each column of a reST simple-table border line."""
    return [m.start() for m in re.finditer(r"=+", border)]


def _cells(line: str, starts: list[int]) -> list[str]:
    """Cut ``line`` at the column starts; a cut that would split a word moves on to the next space."""
    cuts, cells = [], []
    for start in starts[1:]:
        while 0 < start < len(line) and line[start - 1] != " ":
            start += 1
        cuts.append(start)
    for a, b in zip([starts[0], *cuts], [*cuts, None]):
        cells.append(line[a:b].strip())
    return cells


def _tables(lines: list[str]) -> list[str]:
    """Turn each reST simple table (border, header, border, rows, border) into a Markdown table."""
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = BORDER.match(lines[i])
        ends = [j for j in range(i + 1, len(lines)) if BORDER.match(lines[j])][:2] if m else []
        if len(ends) < 2 or any(not lines[k].strip() for k in range(i + 1, ends[1])):
            out.append(lines[i])
            i += 1
            continue
        indent, starts = m.group(1), _columns(lines[i])
        rows: list[list[str]] = []
        for k in [*range(i + 1, ends[0]), *range(ends[0] + 1, ends[1])]:
            cells = _cells(lines[k], starts)
            open_span = rows and rows[-1][0].count("``") % 2 == 1  # a code span that runs on
            if rows and (not cells[0] or open_span) and k > ends[0] + 1:  # a continuation line
                rows[-1] = [f"{a} {b}".strip() for a, b in zip(rows[-1], cells)]
            else:
                rows.append(cells)
        header, body = rows[: ends[0] - i - 1], rows[ends[0] - i - 1 :]
        head = [" ".join(c).strip() for c in zip(*header)] if header else [""] * len(starts)
        out += [""] if out and out[-1].strip() else []
        out += [indent + "| " + " | ".join(head) + " |", indent + "|" + "---|" * len(starts)]
        out += [indent + "| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in body]
        i = ends[1] + 1
    return out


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


def _fence_language(block: list[str]) -> str:
    """A guess at the language of a literal block: a command line, a TOML table, else Python."""
    first = next((b.strip() for b in block if b.strip()), "")
    if first.startswith(("python ", "pip ", "$ ", "mkdocs ", "ray ", "jupyter ")):
        return "bash"
    return "toml" if first.startswith("[") else "python"


def _literal_blocks(lines: list[str]) -> list[str]:
    """Turn each reST literal block (``...::``, a blank line, an indented block) into a fenced code block."""
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        indent = line[: len(line) - len(line.lstrip())]
        is_marker = stripped.endswith("::") and not stripped.startswith("..")
        if not (is_marker and i + 1 < len(lines) and not lines[i + 1].strip()):
            out.append(line)
            i += 1
            continue
        j = i + 1
        while j < len(lines) and not lines[j].strip():
            j += 1
        block_indent = len(lines[j]) - len(lines[j].lstrip()) if j < len(lines) else 0
        if j == len(lines) or block_indent <= len(indent):
            out.append(line)  # no indented block follows: not a literal block
            i += 1
            continue
        block: list[str] = []
        while j < len(lines) and (not lines[j].strip() or len(lines[j]) - len(lines[j].lstrip()) >= block_indent):
            block.append(lines[j][block_indent:])
            j += 1
        while block and not block[-1].strip():
            block.pop()
        text = stripped[:-2]
        if text.strip():
            out.append(indent + (text.rstrip() if text.endswith(" ") else text + ":"))
            out.append("")
        bullet = re.match(r"([*-]|\d+\.)\s+", stripped)  # in a list item: the fence belongs to the item
        fence = indent + " " * (bullet.end() if bullet else 0)
        out += [fence + "```" + _fence_language(block)] + [fence + b if b else "" for b in block] + [fence + "```"]
        if j < len(lines) and lines[j].strip():
            out.append("")
        i = j
    return out


def normalize(text: str) -> str:
    """Return the docstring ``text`` with the fixes above applied."""
    text = ROLE.sub(lambda m: f"`{m.group(1).split('.')[-1] if m.group(0).count('~') else m.group(1)}`", text)
    lines = _tables(_math_blocks(_literal_blocks(text.split("\n"))))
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
