"""The docs' griffe extension (docs/griffe_numpy_fixes.py): reST that the API pages would show raw is turned into
Markdown before mkdocstrings renders it (issue 22, item 3): literal blocks, simple tables, roles."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs"))
griffe = pytest.importorskip("griffe")  # the docs extra
from griffe_numpy_fixes import normalize  # noqa: E402


def test_a_literal_block_becomes_a_fenced_code_block():
    text = "Use the names rather than indices::\n\n    o = split_observation(obs)\n    o.position\n\nAfter."
    assert normalize(text) == (
        "Use the names rather than indices:\n\n```python\no = split_observation(obs)\no.position\n```\n\nAfter."
    )


def test_a_lone_marker_and_a_spaced_one_leave_no_colons():
    assert normalize("Usage:\n\n::\n\n    python x.py --quick\n") == "Usage:\n\n```bash\npython x.py --quick\n```"
    assert normalize("Usage ::\n\n    [tool.x]\n") == "Usage\n\n```toml\n[tool.x]\n```"


def test_a_literal_block_in_a_list_item_stays_in_the_item():
    text = "* declare it in ``pyproject.toml``::\n\n      [a]\n      b = 1\n\n  then more of the item;\n* next"
    assert normalize(text) == (
        "* declare it in ``pyproject.toml``:\n\n  ```toml\n  [a]\n  b = 1\n  ```\n\n  then more of the item;\n* next"
    )


def test_a_simple_table_becomes_a_markdown_table_and_roles_become_code():
    text = "=====  =====\nname   value\n=====  =====\n``a``  :class:`~x.Y`\n=====  =====\n"
    out = normalize(text)
    assert "| name | value |" in out and "| ``a`` | `Y` |" in out
    assert "=====" not in out and "::" not in out
