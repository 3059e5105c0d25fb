"""MkDocs hook: ``<!-- readme: Speed -->`` in a page is replaced by that section of README.md.

Generated README sections (the speed table written by ``experiments/benchmark.py``) then have one
source, shown both on GitHub and in the docs.
"""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
MARKER = re.compile(r"<!-- readme: (.+?) -->")
# README-relative link targets and where the docs have them (docs/gen_pages.py copies the report in)
LINKS = {"](results/report.md)": "](report.md)", "](results/figures/": "](figures/", "](docs/": "]("}


def readme_section(title: str) -> str:
    """The body of the README section ``## <title>`` (without its heading), or an error."""
    text = README.read_text()
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    if match is None:
        raise ValueError(f"README.md has no section '## {title}' (the docs include it)")
    body = match.group(1).strip() + "\n"
    for old, new in LINKS.items():
        body = body.replace(old, new)
    return body


def on_page_markdown(markdown: str, **kwargs) -> str:
    return MARKER.sub(lambda m: readme_section(m.group(1)), markdown)
