"""Both engines from one set of keyword arguments: the PyBullet env and the vector env with ``num_envs=1``.

The two-engine contract (``test_contract_engines.py``) and the wrapper twins use these helpers: :func:`build_both`
gives each engine's env or the exception it raised, :func:`step_both` steps both with one action and returns the
two results, vehicle 0's row of the vector env's.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.vector import TiltedHexarotorVectorEnv


def build(engine: str, **kwargs: Any) -> Any:
    """The ``"pybullet"`` env or the ``"vector"`` env (``num_envs=1``, numpy kernel) of ``kwargs``."""
    if engine == "pybullet":
        return TiltedHexarotorEnv(**kwargs)
    return TiltedHexarotorVectorEnv(1, engine="numpy", **kwargs)


def outcome(engine: str, **kwargs: Any) -> tuple[Any, BaseException | None]:
    """``(env, None)`` when ``engine`` accepts ``kwargs``, else ``(None, the exception)``."""
    try:
        return build(engine, **kwargs), None
    except (TypeError, ValueError, RuntimeError) as exc:
        return None, exc


def build_both(**kwargs: Any) -> tuple[Any, Any, BaseException | None, BaseException | None]:
    """``(single, vector, single's error, vector's error)`` for one set of constructor arguments."""
    single, e1 = outcome("pybullet", **kwargs)
    vector, e2 = outcome("vector", **kwargs)
    return single, vector, e1, e2


def reset_both(single: Any, vector: Any, seed: int = 0) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    """Reset both with ``seed``: ``(obs, vector obs row 0, info, vector info)``."""
    o1, i1 = single.reset(seed=seed)
    o2, i2 = vector.reset(seed=seed)
    return o1, o2[0], i1, i2


def step_both(single: Any, vector: Any, action: Any) -> tuple[tuple, tuple]:
    """Step both with one action (the vector env gets it as a batch of one): the two ``(obs, reward, terminated,
    truncated, info)``, the vector env's reduced to vehicle 0 (its info keys without the ``_key`` masks)."""
    a = np.asarray(action, dtype=np.float64)
    r1 = single.step(a)
    obs, reward, terminated, truncated, info = vector.step(a[None])
    info0 = {k: v[0] for k, v in info.items() if not k.startswith("_")}
    return r1, (obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), info0)


def close_both(single: Any, vector: Any) -> None:
    for env in (single, vector):
        if env is not None:
            env.close()
