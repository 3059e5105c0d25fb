"""``SB3VecEnv``: a Gymnasium 1.x ``VectorEnv`` seen as a stable-baselines3 ``VecEnv``.

stable-baselines3 has its own vectorised API (``step_async``/``step_wait``, ``dones``, a list of info dicts,
the terminal observation in ``infos[i]["terminal_observation"]``, ``"TimeLimit.truncated"``) and ships no
adapter from ``gymnasium.vector.VectorEnv`` (DLR-RM/stable-baselines3#1745 closed without one), so this thin
one is written here. It needs a vector env that autoresets in the same step (``AutoresetMode.SAME_STEP``, the
terminal observation in ``info["final_obs"]``), which is what SB3 assumes; Gymnasium's default next-step
autoreset returns the reset observation one call later, which SB3 cannot take.

A batched env is one object, so ``get_attr``/``env_method`` act on it once and return that result for every
index asked.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv, VectorWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

_RESERVED = ("final_obs", "final_info")


class SB3VecEnv(VecEnv):
    """Present ``env`` (a ``gymnasium.vector.VectorEnv`` with same-step autoreset) to stable-baselines3.

    ``seed(s)`` (SB3's) seeds the next ``reset`` with ``s + i`` for sub-env ``i``; per-env infos are the
    Gymnasium info arrays split at the entries their ``_key`` masks mark.
    """

    def __init__(self, env: VectorEnv) -> None:
        if not isinstance(env, VectorEnv):
            raise TypeError(f"env must be a gymnasium.vector.VectorEnv, got {type(env).__name__}")
        mode = env.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(
                f"stable-baselines3 needs a same-step autoreset (terminal observation in the info); "
                f"env's autoreset_mode is {mode}"
            )
        self.env = env
        self._actions: np.ndarray | None = None
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)

    # ------------------------------------------------------------------ stepping
    def reset(self) -> VecEnvObs:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options[0] if self._options and all(o == self._options[0] for o in self._options) else {}
        obs, info = self.env.reset(seed=seeds, options=options or None)
        self.reset_infos = self._split(info)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_async(actions) must come before step_wait()")
        obs, reward, terminated, truncated, info = self.env.step(self._actions)
        self._actions = None
        terminated, truncated = np.asarray(terminated, bool), np.asarray(truncated, bool)
        dones = terminated | truncated
        infos = self._split(info)
        if dones.any():
            final = info.get("final_obs")
            if final is None:
                raise RuntimeError("the env ended an episode without info['final_obs'] (same-step autoreset)")
            for i in np.flatnonzero(dones).tolist():
                infos[i]["terminal_observation"] = final[i]
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, np.asarray(reward, dtype=np.float32), dones, infos

    def _split(self, info: dict[str, Any]) -> list[dict[str, Any]]:
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for key, value in info.items():
            if key.startswith("_") or key in _RESERVED:
                continue
            mask = info.get(f"_{key}")
            if isinstance(value, np.ndarray) and value.shape[:1] == (self.num_envs,):
                ids = range(self.num_envs) if mask is None else np.flatnonzero(mask).tolist()
                for i in ids:
                    out[i][key] = value[i]
        return out

    def close(self) -> None:
        self.env.close()

    # ------------------------------------------------------------------ attributes
    def _indices(self, indices: VecEnvIndices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices) if isinstance(indices, Iterable) else [int(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.env, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any):
        result = getattr(self.env, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        env: Any = self.env
        found = isinstance(env, wrapper_class)
        while isinstance(env, VectorWrapper) and not found:
            env = env.env
            found = isinstance(env, wrapper_class)
        return [found for _ in self._indices(indices)]
