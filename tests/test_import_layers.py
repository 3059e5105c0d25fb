"""Import structure of model/, controllers/, rl/ and the policy registry: no cycles, no arrow to a higher layer."""

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "hexa_gym"


def _module(path: Path) -> str:
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module(p): p for p in PKG.rglob("*.py")}


def imports(name: str) -> set[str]:
    """Every hexa_gym module ``name`` imports, anywhere in the file (function bodies and TYPE_CHECKING too)."""
    out = set()
    for node in ast.walk(ast.parse(MODULES[name].read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return {m for m in out if m in MODULES and m != name}


def _in(layer: str, name: str) -> bool:
    return name == layer or name.startswith(layer + ".")


OURS = [m for m in MODULES if _in("hexa_gym.model", m) or _in("hexa_gym.controllers", m) or _in("hexa_gym.rl", m)]
OURS += ["hexa_gym.evaluation.registry", "hexa_gym.evaluation.policies"]


def test_no_import_cycle_in_model_controllers_rl_and_the_registry():
    graph = {m: {d for d in imports(m) if d in OURS and not MODULES[d].name == "__init__.py"} for m in OURS}
    cycles = []
    for start in OURS:  # a path back to start through the graph is a cycle
        stack, seen = [(start, (start,))], set()
        while stack:
            node, path = stack.pop()
            for nxt in graph[node]:
                if nxt == start:
                    cycles.append(" -> ".join((*path, start)))
                elif nxt not in seen:
                    seen.add(nxt)
                    stack.append((nxt, (*path, nxt)))
    assert cycles == []


HIGHER = {
    "hexa_gym.model": (
        "task",
        "disturbances",
        "protocol",
        "envs",
        "vector",
        "wrappers",
        "controllers",
        "rl",
        "evaluation",
    ),
    "hexa_gym.controllers": ("envs", "vector", "wrappers", "rl", "evaluation"),
    "hexa_gym.evaluation.registry": ("rl", "envs", "vector", "wrappers", "controllers"),
    "hexa_gym.evaluation.policies": ("rl",),
}


@pytest.mark.parametrize("layer", sorted(HIGHER))
def test_no_import_from_a_higher_layer(layer):
    bad = [
        f"{m} imports {d}"
        for m in MODULES
        if _in(layer, m)
        for d in imports(m)
        if any(_in(f"hexa_gym.{h}", d) for h in HIGHER[layer])
    ]
    assert bad == []


def test_rl_features_and_residual_do_not_import_each_other():
    assert "hexa_gym.rl.residual" not in imports("hexa_gym.rl.features")
    assert "hexa_gym.rl.config" in imports("hexa_gym.rl.features")
