"""Generated blocks in a Markdown file: the one writer of the README's speed and RL tables, and the docs' reader.

A block is the text between ``<!-- NAME:start ... -->`` and ``<!-- NAME:end -->``; the start marker
may carry a note on the command that writes it. :func:`replace_block` rewrites one block and nothing
else, through a temporary file renamed over the original, and refuses a file without the markers.
:func:`readme_section` gives a ``## Title`` section of the README with its links made relative to the docs
(what ``docs/hooks.py`` puts in a page at ``<!-- readme: Title -->``), so a generated block has one source.

The scripts that write a block (``benchmark.py --readme``, ``train_residual.py --evaluate --readme``) import it
from beside them; it is not part of the installed package.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

DOCS_LINKS = {"](results/report.md)": "](report.md)", "](results/figures/": "](figures/", "](docs/": "]("}
"""README-relative link targets and where the docs have them (``docs/gen_pages.py`` copies the report in)."""


def markers(name: str, command: str = "") -> tuple[str, str]:
    """The start and end markers of block ``name`` (the start one names ``command`` when given)."""
    note = f" (written by {command})" if command else ""
    return f"<!-- {name}:start{note} -->", f"<!-- {name}:end -->"


def replace_block(path: str | Path, name: str, body: str, command: str = "") -> Path:
    """Replace block ``name`` of the Markdown file ``path`` by ``body``; returns the path.

    Raises ``ValueError`` naming the missing markers, so a file is never rewritten by surprise.
    """
    path = Path(path)
    text = path.read_text()
    head, end = markers(name)
    start = text.find(head[: -len(" -->")])  # the start marker, whatever command note it carries
    stop = text.find(end)
    if start < 0 or stop < start:
        raise ValueError(f"{path} has no {name!r} block: add the lines {markers(name, command)[0]!r} and {end!r}")
    block = markers(name, command)[0] + "\n" + body.rstrip() + "\n" + end
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    tmp.write_text(text[:start] + block + text[stop + len(end) :])
    os.replace(tmp, path)
    return path


def readme_section(readme: str | Path, title: str) -> str:
    """The body of the section ``## <title>`` of ``readme`` (without its heading), links rewritten for the docs
    (:data:`DOCS_LINKS`); ``ValueError`` naming the title if there is none."""
    text = Path(readme).read_text()
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    if match is None:
        raise ValueError(f"{Path(readme).name} has no section '## {title}' (the docs include it)")
    body = match.group(1).strip() + "\n"
    for old, new in DOCS_LINKS.items():
        body = body.replace(old, new)
    return body
