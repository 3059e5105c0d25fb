"""Registers the RL policies with the evaluation's registry (the ``hexa_gym.policies`` entry point ``rl``).

``pyproject.toml`` declares ``rl = "hexa_gym.rl.registration:register"`` in the ``hexa_gym.policies`` group, so the
evaluation finds ``rl_residual`` and ``rl_policy`` (the end-to-end policy) at its first lookup without importing :mod:`hexa_gym.rl` itself. Registering costs
no torch or stable-baselines3 import: the checkpoint is loaded when a run builds the policy.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hexa_gym.evaluation.registry import PolicyUnavailable, register_policy


def _unavailable(name: str, checkpoint: Path) -> str | None:
    """``None`` if the policy ``name`` shipped as ``checkpoint`` (and its ``.json``) can be built here, else why not
    (the sweep prints it and skips the policy)."""
    for path in (checkpoint, checkpoint.with_suffix(".json")):
        if not path.is_file():
            return f"{name} skipped: checkpoint file not found: {path}"
    # find_spec, not an import: importing stable-baselines3 imports torch (1.1 s), which a sweep's process that
    # flies no RL policy never needs; a broken install is still reported, as PolicyUnavailable when loading
    for module, package in (("stable_baselines3", "stable-baselines3"), ("torch", "torch")):
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError) as exc:  # ValueError: a module set to None in sys.modules
            return f"{name} skipped: {package} is not installed ({exc})"
        if not found:
            return f"{name} skipped: {package} is not installed (No module named '{module}')"
    return None


def _load(name: str, load: Callable[[], Any]) -> Any:
    """``load()``, with a missing checkpoint or stable-baselines3 as :class:`PolicyUnavailable` naming ``name``,
    and torch on one thread (one process per core already)."""
    try:
        policy = load()
    except (ImportError, FileNotFoundError) as exc:
        raise PolicyUnavailable(f"{name} skipped: {type(exc).__name__}: {exc}") from exc
    import torch

    torch.set_num_threads(1)
    return policy


def rl_residual_unavailable() -> str | None:
    """``None`` if the shipped residual can be built here, else why not."""
    from hexa_gym.rl.policy import SHIPPED_CHECKPOINT

    return _unavailable("rl_residual", SHIPPED_CHECKPOINT)


def rl_residual(env: Any) -> Any:
    """The shipped PPO residual on its base controller, matched to ``env``; :class:`PolicyUnavailable` when the
    checkpoint or stable-baselines3 is missing."""

    def load() -> Any:
        from hexa_gym.rl.policy import ResidualPolicy

        return ResidualPolicy.load(env=env)

    return _load("rl_residual", load)


def rl_policy_unavailable() -> str | None:
    """``None`` if the shipped end-to-end policy can be built here, else why not."""
    from hexa_gym.rl.end_to_end import SHIPPED_POLICY

    return _unavailable("rl_policy", SHIPPED_POLICY)


def rl_policy(env: Any) -> Any:
    """The shipped end-to-end PPO policy (observation -> wrench, no base controller), matched to ``env``;
    :class:`PolicyUnavailable` when the checkpoint or stable-baselines3 is missing."""

    def load() -> Any:
        from hexa_gym.rl.end_to_end import EndToEndPolicy

        return EndToEndPolicy.load(env=env)

    return _load("rl_policy", load)


def register() -> None:
    """Add ``rl_residual`` and ``rl_policy`` to :data:`hexa_gym.evaluation.registry.POLICIES` (the entry point's
    hook)."""
    register_policy(
        "rl_residual",
        rl_residual,
        description="PPO residual wrench on its base controller (shipped checkpoint)",
        control_hz=250,
        batched=True,
        available=rl_residual_unavailable,
        replace=True,
    )
    register_policy(
        "rl_policy",
        rl_policy,
        description="end-to-end PPO policy: observation to an allocated wrench, no base controller (shipped checkpoint)",
        control_hz=250,
        batched=True,
        available=rl_policy_unavailable,
        replace=True,
    )
