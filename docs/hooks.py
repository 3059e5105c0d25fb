"""MkDocs hook: ``<!-- readme: Speed -->`` in a page is replaced by that section of README.md.

Generated README sections (the speed table written by ``experiments/benchmark.py``) then have one
source, shown both on GitHub and in the docs. The reading is :func:`blocks.readme_section` of
``experiments/blocks.py``, the project's one Markdown block module.
"""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "experiments"))
from blocks import readme_section  # noqa: E402

README = ROOT / "README.md"
MARKER = re.compile(r"<!-- readme: (.+?) -->")


def on_page_markdown(markdown: str, **kwargs) -> str:
    return MARKER.sub(lambda m: readme_section(README, m.group(1)), markdown)
