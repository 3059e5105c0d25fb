"""``ResidualPolicy``: a trained residual plus its base controller, with the SB3 ``predict`` signature.

A checkpoint is two files with one stem: ``NAME.zip`` (the stable-baselines3 PPO model) and
``NAME.json`` (the :class:`~hexa_gym.rl.config.ResidualConfig`, the base policy's name, and the
training record). ``ResidualPolicy.load()`` with no path loads the checkpoint shipped in
``hexa_gym/rl/checkpoints/``.
"""

from __future__ import annotations

import json
import os
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexa_gym.controllers.policy_io import observation_batch
from hexa_gym.model.allocation import Allocator
from hexa_gym.model.params import DEFAULT_CONTROL_HZ
from hexa_gym.rl.config import ResidualConfig
from hexa_gym.rl.features import (
    FEATURE_NAMES,
    N_FEATURES,
    applied_residual,
    leaky_integral,
    residual_features,
    residual_speeds,
)
from hexa_gym.task.observation import EULER, OBS_SIZE

Array = NDArray[np.float64]

SHIPPED_CHECKPOINT = Path(str(resources.files("hexa_gym.rl") / "checkpoints" / "residual_ppo_pd.zip"))
"""The checkpoint that ``ResidualPolicy.load()`` loads."""

BASE_POLICIES = ("pd", "smc", "adrc", "feedforward")
"""Bases by name: the classical controllers, and ``"feedforward"`` (the hover wrench alone, which makes the learned
wrench the whole command: :class:`~hexa_gym.rl.end_to_end.GravityFeedforward`, the end-to-end policy's zero)."""

ACTIONS = {"residual": "residual_wrench", "end_to_end": "wrench"}
"""What a checkpoint's action is, by its kind: a residual wrench on a base controller, or the whole wrench about
the hover wrench (:mod:`hexa_gym.rl.end_to_end`). Both are allocated to rotor speeds, the env's action mode."""

ENV_ACTION_MODE = "speeds"
"""The action mode of the env a checkpoint drives (its policy outputs rotor speeds)."""


def make_base(name: str, env: Any | None = None, **kwargs: Any) -> Any:
    """Build a base controller by name (``"pd"``, ``"smc"``, ``"adrc"`` or ``"feedforward"``), matched to ``env``
    if given."""
    from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy
    from hexa_gym.rl.feedforward import GravityFeedforward

    classes = {"pd": PDPolicy, "smc": SMCPolicy, "adrc": ADRCPolicy, "feedforward": GravityFeedforward}
    if name not in classes:
        raise ValueError(f"unknown base policy {name!r}; choose one of {', '.join(BASE_POLICIES)}")
    cls = classes[name]
    return cls.from_env(env, **kwargs) if env is not None else cls(**kwargs)


class ResidualPolicy:
    """Base controller plus a learned residual wrench, as one deterministic policy.

    Parameters
    ----------
    model:
        A stable-baselines3 model whose action lies in [-1, 1]^6 (scaled by ``config.scale``).
    base:
        The base policy (rotor speeds out), e.g. ``PDPolicy()``.
    config:
        The :class:`ResidualConfig` the model was trained with.
    params:
        Nominal params for the allocation (default: the base's).

    The residual is recomputed every ``config.repeat`` calls and held in between, as in training.
    Call ``reset()`` (or pass ``episode_start``) at the start of each episode.

    ``load()`` reads a checkpoint of the kind :attr:`KIND` (``"residual"``; :class:`~hexa_gym.rl.end_to_end.
    EndToEndPolicy` reads ``"end_to_end"``).

    ``predict`` takes one observation (30,) or a batch (N, 30) and is array code throughout: the features of the
    vehicles whose residual is due go through the actor in one call, and the wrenches are allocated together.
    """

    KIND = "residual"
    """The kind of checkpoint :meth:`load` reads (:data:`ACTIONS`)."""
    DEFAULT_CHECKPOINT = SHIPPED_CHECKPOINT
    """What :meth:`load` reads without a path."""

    def __init__(
        self,
        model: Any,
        base: Any,
        config: ResidualConfig,
        params: Any | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        self.model = model
        self.base = base
        self.config = config
        self.metadata = metadata or {}
        self.allocator = Allocator(params if params is not None else base.params)
        self._scale = np.array(config.scale)
        self._dt = config.repeat * float(getattr(base, "control_dt", 1.0 / DEFAULT_CONTROL_HZ))
        self._clear(1)

    def _clear(self, n: int) -> None:
        """Per-vehicle memory for ``n`` vehicles: the leaky integral (m s), the held residual, the call count."""
        self._integral = np.zeros((n, 3))
        self._held = np.zeros((n, 6))
        self._count = np.zeros(n, dtype=np.int64)

    # ----------------------------------------------------------------- loading
    @classmethod
    def load(cls, path: str | Path | None = None, base: Any | None = None, env: Any | None = None) -> Any:
        """Load a checkpoint (default: the shipped one).

        Parameters
        ----------
        path:
            ``NAME.zip``; ``NAME.json`` must lie beside it.
        base:
            Base policy to use instead of the one named in the metadata.
        env:
            If given, the base is built with ``from_env(env)`` (rates and nominal params of that env).

        Raises ``FileNotFoundError`` naming the path if a file is missing, and ``ValueError`` naming the
        path if it cannot be read as a checkpoint, if its spaces do not match the residual's
        (observation ``(N_FEATURES,)``, action ``(6,)``), if its observation layout (the feature names in its
        record) or its action (:data:`ACTIONS`) is not this class's, or if ``env`` does not give the 30-float
        observation or take rotor speeds; each message names both sides.
        """
        if path is not None and not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"path must be a str or os.PathLike to NAME.zip, got {type(path).__name__}")
        zip_path = cls.DEFAULT_CHECKPOINT if path is None else Path(path)
        try:
            if zip_path.suffix != ".zip":
                zip_path = zip_path.with_suffix(".zip")
            meta_path = zip_path.with_suffix(".json")
            missing = [f for f in (zip_path, meta_path) if not f.is_file()]
        except ValueError as exc:  # an empty name, a NUL byte
            raise ValueError(f"path {str(path)!r} is not a checkpoint file name NAME.zip: {exc}") from None
        if missing:
            raise FileNotFoundError(f"residual checkpoint file not found: {missing[0]}")
        try:
            metadata = json.loads(meta_path.read_text())
            config = ResidualConfig(**metadata["config"])
            base_name = metadata.get("base", "pd")
            if base_name not in BASE_POLICIES:
                raise ValueError(f"'base' must be one of {', '.join(BASE_POLICIES)}, got {base_name!r}")
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise ValueError(f"corrupt residual checkpoint metadata {meta_path}: {exc}") from exc
        cls._check_interface(zip_path, metadata, env)
        try:
            from hexa_gym.rl.loading import load_ppo

            model = load_ppo(str(zip_path))
        except Exception as exc:  # SB3 raises zipfile/pickle/torch errors for a bad file
            raise ValueError(f"corrupt residual checkpoint {zip_path}: {type(exc).__name__}: {exc}") from exc
        if getattr(model.action_space, "shape", None) != (6,):
            raise ValueError(
                f"residual checkpoint {zip_path} has action shape {model.action_space.shape}, expected (6,)"
            )
        obs_shape = getattr(model.observation_space, "shape", None)
        if obs_shape != (N_FEATURES,):  # checked here, not at the first predict
            raise ValueError(
                f"residual checkpoint {zip_path} has observation shape {obs_shape}, expected ({N_FEATURES},): "
                "the residual features of hexa_gym.rl.features"
            )
        if base is None:
            base = make_base(base_name, env)
        return cls(model, base, config, metadata=metadata)

    @classmethod
    def _check_interface(cls, zip_path: Path, metadata: dict[str, Any], env: Any | None) -> None:
        """``ValueError`` naming both sides when the checkpoint's observation layout or action is not this class's,
        or ``env``'s observation or action mode is not the one the checkpoint was trained on."""
        layout = metadata.get("observation_layout", list(FEATURE_NAMES))  # older records: today's features
        if list(layout) != list(FEATURE_NAMES):
            raise ValueError(
                f"checkpoint {zip_path} has observation layout {list(layout)}, but {cls.__name__} feeds "
                f"{list(FEATURE_NAMES)} (hexa_gym.rl.features)"
            )
        kind = metadata.get("kind", "residual")
        action = ACTIONS.get(kind, kind)
        if action != ACTIONS[cls.KIND]:
            raise ValueError(
                f"checkpoint {zip_path} has action {action!r} ({kind} policy), but {cls.__name__} applies "
                f"{ACTIONS[cls.KIND]!r} ({cls.KIND} policy)"
            )
        if env is None:
            return
        mode = getattr(env.unwrapped, "action_mode", ENV_ACTION_MODE)
        if mode != ENV_ACTION_MODE:
            raise ValueError(
                f"checkpoint {zip_path} drives an env in action_mode={ENV_ACTION_MODE!r}, but the env's action mode "
                f"is {mode!r}"
            )
        shape = getattr(getattr(env, "observation_space", None), "shape", None)
        if shape is not None and tuple(shape[-1:]) != (OBS_SIZE,):
            raise ValueError(
                f"checkpoint {zip_path} reads the ({OBS_SIZE},) observation of hexa_gym.task.observation, but the "
                f"env's observation has shape {shape}"
            )

    # ----------------------------------------------------------------- interface
    def reset(self) -> None:
        """Clear the residual's and the base's internal state."""
        self._clear(len(self._count))
        if hasattr(self.base, "reset"):
            self.base.reset()

    def predict(
        self,
        observation: ArrayLike,
        state: Any = None,
        episode_start: ArrayLike | None = None,
        deterministic: bool = True,
    ) -> tuple[Array, Any]:
        """Rotor speeds (rad/s) for ``observation`` of shape (30,) or (n_envs, 30) (SB3 signature)."""
        batch, starts, single = observation_batch(observation, episode_start)
        n = batch.shape[0]
        if len(self._count) != n:
            self._clear(n)
        if starts.any():
            self._integral[starts], self._held[starts], self._count[starts] = 0.0, 0.0, 0
        direct = hasattr(self.base, "body_wrench")  # a base that gives its wrench (the end-to-end policy's zero)
        if not direct:
            base_obs, base_starts = (batch[0], bool(starts[0])) if single else (batch, starts)
            base_speeds, _ = self.base.predict(base_obs, episode_start=base_starts, deterministic=True)
            base_speeds = np.asarray(base_speeds, dtype=float).reshape(n, -1)
        due = self._count % self.config.repeat == 0
        if due.any():
            integral = leaky_integral(self._integral[due], batch[due], self._dt, self.config.integral_tau_s)
            self._integral[due] = integral
            action = self.residual_action(residual_features(batch[due], integral, self.config), deterministic)
            self._held[due] = applied_residual(np.clip(action, -1.0, 1.0) * self._scale, self.config)
        self._count += 1
        if direct:
            out, _ = residual_speeds(self.allocator, None, self._held, batch[:, EULER], self.base.body_wrench(batch))
        else:
            out, _ = residual_speeds(self.allocator, base_speeds, self._held, batch[:, EULER])
        return (out[0] if single else out), state

    def residual_action(self, features: NDArray[np.float32], deterministic: bool = True) -> Array:
        """The model's action in [-1, 1]^6 for features (N, 21), one call for the batch: the Gaussian's mean
        (``deterministic``, straight through the torch actor without gradients) or a sample (SB3's predict)."""
        if not deterministic:
            action, _ = self.model.predict(features, deterministic=False)
            return np.asarray(action, dtype=float)
        import torch

        with torch.no_grad():
            mean = self.model.policy.get_distribution(torch.as_tensor(features)).mode()
        return mean.numpy().astype(float)

    @property
    def residual(self) -> Array:
        """The residual wrench held now (world force N, body torque N m) of the first env."""
        return self._held[0].copy()
