"""The house's rules, read from the code: no import cycles, and no import from a lower layer to a higher one.

The layers, from the ground up (docs/architecture.md): ``validation``; ``model``; ``task``; ``disturbances`` and
``protocol``; the engines ``envs`` (PyBullet) and ``vector`` (arrays), which never import each other; ``wrappers``;
``controllers``; ``evaluation``; ``rl`` (which registers its policies with the evaluation); the ``hexa-gym`` command
(``cli``, ``__main__``), which dispatches to all of them. Every import of a
``hexa_gym`` module counts, the lazy ones inside functions included.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "hexa_gym"
LAYERS = {
    "validation": 0,
    "model": 1,
    "task": 2,
    "disturbances": 3,
    "protocol": 3,
    "envs": 4,
    "vector": 4,
    "wrappers": 5,
    "controllers": 6,
    "evaluation": 7,
    "rl": 8,
    "cli": 9,
    "__main__": 9,
}
ENGINES = {"envs", "vector"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """The hexa_gym modules ``path`` imports (a ``from pkg import name`` counts ``pkg.name`` when that is a module)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("hexa_gym")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("hexa_gym") and not node.level:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in MODULES else node.module)
    return {m for m in found if m != "hexa_gym"}  # the bare package only registers the env id


MODULES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
GRAPH = {name: _imports(path) for name, path in MODULES.items()}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


def test_every_module_belongs_to_a_layer():
    homeless = sorted(m for m in MODULES if m != "hexa_gym" and _layer(m) is None)
    assert homeless == [], f"modules outside every layer of the house: {homeless}"


def test_no_import_runs_back_up_a_layer():
    back = []
    for module, targets in GRAPH.items():
        here = _layer(module)
        for target in targets:
            there = _layer(target)
            if here is None or there is None or here == there:
                continue
            if LAYERS[there] > LAYERS[here] or (here in ENGINES and there in ENGINES):
                back.append(f"{module} -> {target}")
    assert back == [], "imports from a lower layer to a higher one (or between the engines):\n" + "\n".join(back)


def test_no_import_cycles():
    """Tarjan's strongly connected components over the module graph: every component is one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in GRAPH.get(v, ()):
            if w not in MODULES:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(MODULES)))
    for v in sorted(MODULES):
        if v not in index:
            visit(v)
    assert cycles == [], f"import cycles: {cycles}"


@pytest.mark.parametrize(
    "module, absent",
    [
        ("hexa_gym.vector", ("pybullet", "hexa_gym.envs", "hexa_gym.wrappers")),
        ("hexa_gym.task", ("pybullet", "hexa_gym.envs", "hexa_gym.vector", "hexa_gym.wrappers")),
        ("hexa_gym.evaluation", ("hexa_gym.rl", "stable_baselines3", "torch")),
    ],
)
def test_a_layer_imports_without_the_layers_above(module, absent):
    code = (
        f"import sys, {module}\n"
        f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {absent!r} or m.startswith({absent!r}))\n"
        "print(bad); sys.exit(1 if bad else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=PACKAGE.parent)
    assert done.returncode == 0, f"import {module} loaded {done.stdout.strip()} {done.stderr[-500:]}"
