"""Generated blocks in a Markdown file: the one writer of the speed table (docs/speed.md) and the RL table
(docs/rl.md).

A block is the text between ``<!-- NAME:start ... -->`` and ``<!-- NAME:end -->``; the start marker
may carry a note on the command that writes it. :func:`replace_block` rewrites one block and nothing
else, through a temporary file renamed over the original, and refuses a file without the markers. Each block
lives in the one page that shows it; nothing includes another file's section.

The scripts that write a block (``benchmark.py --readme docs/speed.md``, ``train_residual.py --evaluate --readme
docs/rl.md``) import it from beside them; it is not part of the installed package.
"""

from __future__ import annotations

import os
from pathlib import Path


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
