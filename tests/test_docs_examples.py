"""The first numbers a user sees move (issue 19, item 9): the README's first flight and the vector example of the
docs start away from their reference, and print what their pages say they print."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def example(page: Path, after: str = "") -> tuple[str, str]:
    """The first ```python block of ``page`` after the heading ``after``, and the ```text block that follows it."""
    text = page.read_text()
    text = text[text.index(after) :] if after else text
    code = re.search(r"```python\n(.*?)```", text, re.S)
    shown = re.search(r"```text\n(.*?)```", text[code.end() :], re.S)
    return code.group(1), shown.group(1)


def numbers(text: str) -> np.ndarray:
    return np.array([float(x) for x in re.findall(r"-?\d+\.?\d*", text)])


def run(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def test_the_readme_first_flight_takes_off_and_prints_what_the_readme_shows():
    code, shown = example(ROOT / "README.md", "## A first flight")
    printed = run(code)
    assert printed.splitlines()[0].startswith("t = 1 s")
    np.testing.assert_allclose(numbers(printed), numbers(shown), atol=2e-3)  # m: the printed 3 decimals
    z = [float(line.split("[")[1].split()[2].rstrip("]")) for line in printed.splitlines()]
    assert z[0] > 0.4 and z[-1] > 1.99  # it moved: 0.5 m up after 1 s, at 2 m by the end


def test_the_quick_start_flies_the_same_take_off_as_the_readme():
    readme, _ = example(ROOT / "README.md", "## A first flight")
    docs, shown = example(ROOT / "docs" / "quickstart.md", "## A first flight")
    strip = lambda code: [ln for ln in code.splitlines() if ln.strip() and not ln.startswith(("#", "policy.dis"))]  # noqa: E731
    assert strip(readme) == strip(docs)
    assert shown == example(ROOT / "README.md", "## A first flight")[1]


@pytest.mark.slow
def test_the_vector_example_moves_a_thousand_vehicles():
    code, shown = example(ROOT / "docs" / "vector.md")
    printed = run(code)
    np.testing.assert_allclose(numbers(printed), numbers(shown), atol=0.02)  # cm / m of its 2-decimal prints
    assert "mean z 1.5" in printed.splitlines()[0]  # half way up after 1 s
