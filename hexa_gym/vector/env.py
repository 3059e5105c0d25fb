"""``TiltedHexarotorVectorEnv``: N tilted hexarotors in arrays, a ``gymnasium.vector.VectorEnv``.

The same model as :class:`~hexa_gym.envs.tilted_hexarotor.TiltedHexarotorEnv` (rotor lag, thrust, drag
torque, allocation from the geometry, gravity, observation, reward, termination, truncation), integrated by
:mod:`hexa_gym.vector.engine` instead of PyBullet. See the README section "Many vehicles at once".
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.allocation import Allocator
from hexa_gym.model.kinematics import (
    euler_rates_from_body_components,
)
from hexa_gym.model.motor import motor_decays
from hexa_gym.model.params import HexarotorParams
from hexa_gym.protocol import HEXA_GYM_LAYOUT
from hexa_gym.task.episodes import TaskSampler, VehicleTasks
from hexa_gym.task.observation import OBS_SIZE
from hexa_gym.task.reward import RewardWeights, tracking_reward
from hexa_gym.task.termination import NUMERICAL, REASONS, crash_codes, crash_flags
from hexa_gym.task.trajectories import Trajectory
from hexa_gym.vector.engine import HAVE_NUMBA, BatchModel, BatchState, control_step
from hexa_gym.vector.params import BatchParams, allocation_matrices
from hexa_gym.vector.protocol import BatchedProtocol

Array = NDArray[np.float64]
_REASONS = np.array(REASONS, dtype=object)


class TiltedHexarotorVectorEnv(VehicleTasks, BatchedProtocol, VectorEnv):
    """N independent ``TiltedHexarotor-v0`` vehicles stepped together in numpy.

    Arguments are those of :class:`~hexa_gym.envs.tilted_hexarotor.TiltedHexarotorEnv` (``task``,
    ``duration``, ``initial_state``, ``physics_hz``, ``control_hz``, ``params``, ``action_mode``,
    ``reward_weights``, ``max_tilt_deg``, ``bounds``, ``init_noise``) plus ``num_envs`` (>= 1). ``params``
    is the *nominal* airframe (action space, wrench mixer, what every reset restores); pass
    ``true_params`` (a :class:`HexarotorParams`, a sequence of N, or a :class:`BatchParams`) to simulate
    other airframes from the start; resets keep them. ``engine``: ``"numpy"`` (array code), ``"numba"`` (the same
    kernels compiled in one loop, needs numba) or ``"auto"`` (default: numba when it is installed).

    Per-vehicle tasks: ``task_sampler(rng) -> (task, initial_state)`` (instead of ``task`` and
    ``initial_state``) is called at every reset of vehicle ``i``, autoresets included, with ``np_randoms[i]``
    and gives that vehicle's task and start for its new episode (:mod:`hexa_gym.task.episodes`);
    ``init_noise`` then perturbs that start. ``tasks`` lists each vehicle's current task.

    Observations ``(N, 30)``, actions ``(N, 6)``, rewards, terminations and truncations ``(N,)``.
    Autoreset follows Gymnasium 1.x's default (``AutoresetMode.NEXT_STEP``): the step after an episode
    ends resets that vehicle (its action is ignored; reward 0, not terminated, not truncated).
    ``reset(seed=s)`` seeds vehicle ``i`` with ``s + i`` (as ``SyncVectorEnv`` does), so vehicle ``i`` starts
    as a single env reset with ``seed=s + i``.

    The wrapper protocol (:mod:`hexa_gym.protocol`) in batched form: ``sim_time`` (N,), ``set_external_wrench
    (source, force_world (N, 3) or (3,), torque_body)``, ``clear_external_wrench``, ``external_wrench``,
    ``true_state`` (a :class:`State` of (N, ...) arrays), ``true_params`` (a :class:`BatchParams`),
    ``set_true_params(params, env_ids=None)``, ``rotor_effectiveness`` (N, n), ``set_rotor_effectiveness
    (values, env_ids=None)``, ``np_randoms`` (one generator per vehicle, for the start noise only: wrappers
    keep their own streams) and ``just_reset`` (N,) bool: the vehicles the last ``reset``/``step`` call reset
    (wrappers re-apply their effects there). ``observation_layout``: where x1, x2 sit in each observation.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    observation_layout = HEXA_GYM_LAYOUT  # where x1, x2 are in each vehicle's observation (for VectorSensorNoise)

    def __init__(
        self,
        num_envs: int = 1,
        task: Trajectory | None = None,
        duration: float = 10.0,
        initial_state: str | dict[str, Any] = "air",
        physics_hz: int = 1000,
        control_hz: int = 250,
        params: HexarotorParams | None = None,
        true_params: HexarotorParams | Sequence[HexarotorParams] | BatchParams | None = None,
        action_mode: str = "speeds",
        render_mode: str | None = None,
        reward_weights: RewardWeights | None = None,
        max_tilt_deg: float = 60.0,
        bounds: tuple[tuple[float, float], ...] = ((-10.0, 10.0), (-10.0, 10.0), (-1.0, 20.0)),
        init_noise: tuple[float, float] = (0.0, 0.0),
        engine: str = "auto",
        task_sampler: TaskSampler | None = None,
    ) -> None:
        if engine not in ("auto", "numpy", "numba"):
            raise ValueError(f"engine must be 'auto', 'numpy' or 'numba', got {engine!r}")
        if engine == "numba" and not HAVE_NUMBA:
            raise ValueError("engine='numba' needs numba (pip install numba); use 'numpy' or 'auto'")
        self.engine = "numba" if engine == "numba" or (engine == "auto" and HAVE_NUMBA) else "numpy"
        if not (isinstance(num_envs, (int, np.integer)) and not isinstance(num_envs, bool) and num_envs >= 1):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        for name, rate in (("physics_hz", physics_hz), ("control_hz", control_hz)):
            if not (isinstance(rate, (int, np.integer)) and rate > 0):
                raise ValueError(f"{name} must be a positive integer in Hz, got {rate!r}")
        if physics_hz % control_hz != 0:
            raise ValueError(f"physics_hz ({physics_hz}) must be a multiple of control_hz ({control_hz})")
        if action_mode not in ("speeds", "wrench"):
            raise ValueError(f"action_mode must be 'speeds' or 'wrench', got {action_mode!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode must be None (the vector engine does not render), got {render_mode!r}")
        params = HexarotorParams() if params is None else params
        if not isinstance(params, HexarotorParams):
            raise TypeError(f"params must be a HexarotorParams, got {type(params).__name__}")
        if not (math.isfinite(max_tilt_deg) and 0.0 < max_tilt_deg <= 90.0):
            raise ValueError(f"max_tilt_deg must be in (0, 90] deg, got {max_tilt_deg!r}")
        self.bounds = np.asarray(bounds, dtype=float)
        if self.bounds.shape != (3, 2) or not np.all(self.bounds[:, 0] < self.bounds[:, 1]):
            raise ValueError(
                f"bounds must be ((xmin, xmax), (ymin, ymax), (zmin, zmax)) with min < max, got {bounds!r}"
            )
        self._bounds_l = self.bounds.tolist()
        noise = np.asarray(init_noise, dtype=float)
        if noise.shape != (2,) or not np.all(np.isfinite(noise)) or np.any(noise < 0):
            raise ValueError(f"init_noise must be two numbers >= 0 (m, rad), got {init_noise!r}")

        n = params.n_rotors
        self.num_envs = int(num_envs)
        self.params = params
        self.allocator = Allocator(params)
        self.physics_hz, self.control_hz = int(physics_hz), int(control_hz)
        self.physics_dt, self.control_dt = 1.0 / self.physics_hz, 1.0 / self.control_hz
        self.substeps = self.physics_hz // self.control_hz
        self.action_mode = action_mode
        self.render_mode = None
        self.reward_weights = reward_weights or RewardWeights()
        self.max_tilt = math.radians(max_tilt_deg)
        self.init_noise = noise
        self._omega_max = float(params.omega_max)
        self._init_tasks(task, duration, initial_state, task_sampler)

        if action_mode == "speeds":
            self.single_action_space = spaces.Box(0.0, params.omega_max, (n,), np.float32)
        else:
            f_max = n * params.max_thrust
            t_max = f_max * (params.arm_length + params.sigma)
            high = np.array([f_max] * 3 + [t_max] * 3, dtype=np.float32)
            self.single_action_space = spaces.Box(-high, high, dtype=np.float32)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (OBS_SIZE,), np.float64)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)

        N = self.num_envs
        self._reset_params = self._as_batch(params if true_params is None else true_params)
        self._state = BatchState.zeros(N, n)
        self._effectiveness = np.ones((n, N))
        self._wrench_sources: dict[str, tuple[Array, Array]] = {}
        self._ext_f, self._ext_t = np.zeros((3, N)), np.zeros((3, N))
        self._steps = np.zeros(N, dtype=np.int64)
        self._took_off = np.zeros(N, dtype=bool)
        self._autoreset = np.zeros(N, dtype=bool)
        self.just_reset = np.zeros(N, dtype=bool)
        self._command = np.zeros((n, N))
        self._n_clipped = np.zeros(N, dtype=np.int64)
        self._obs = np.zeros((N, OBS_SIZE))
        self.np_randoms = [seeding.np_random()[0] for _ in range(N)]
        self._apply_params(self._reset_params, np.arange(N), first=True)
        self._needs_reset = True

    # ------------------------------------------------------------------ configuration
    def _as_batch(self, params: HexarotorParams | Sequence[HexarotorParams] | BatchParams) -> BatchParams:
        if isinstance(params, BatchParams):
            if params.num_envs != self.num_envs:
                raise ValueError(f"true_params must hold {self.num_envs} vehicles, got {params.num_envs}")
            batch = params
        else:
            batch = BatchParams.from_params(params, self.num_envs)
        if (batch.n_rotors, batch.omega_max) != (self.params.n_rotors, self.params.omega_max):
            raise ValueError("true params must keep the nominal n_rotors and omega_max")
        return batch

    def _apply_params(self, batch: BatchParams, ids: NDArray[np.intp], first: bool = False) -> None:
        """Simulate ``batch`` (a batch of len(ids) or of N) for the vehicles ``ids``."""
        if first:
            self._true = batch
            self._mass = batch.mass.copy()
            self._inertia = batch.inertia.T.copy()
            self._F = allocation_matrices(batch).transpose(1, 2, 0).copy()  # (6, n, N)
            self._k_f = batch.k_f.copy()
            self._up, self._down = (
                np.asarray(d, float) for d in motor_decays(self.physics_dt, batch.tau_up, batch.tau_down)
            )
            self._hover_speed = batch.hover_speed
        else:
            sub = batch if batch.num_envs == len(ids) else batch.select(ids)
            merged = {name: getattr(self._true, name).copy() for name in BatchParams.field_names()}
            for name in merged:
                merged[name][ids] = getattr(sub, name)
            self._true = BatchParams(**merged, n_rotors=batch.n_rotors, omega_max=batch.omega_max, g=batch.g)
            self._mass[ids] = sub.mass
            self._inertia[:, ids] = sub.inertia.T
            self._F[:, :, ids] = allocation_matrices(sub).transpose(1, 2, 0)
            self._k_f[ids] = sub.k_f
            up, down = motor_decays(self.physics_dt, sub.tau_up, sub.tau_down)
            self._up[ids], self._down[ids] = up, down
            self._hover_speed[ids] = sub.hover_speed
        shared = bool(np.all(self._F == self._F[:, :, :1]))
        self._model = BatchModel(
            mass=self._mass,
            inertia=self._inertia,
            gain=self._k_f * self._effectiveness,
            decay_up=self._up,
            decay_down=self._down,
            allocation=self._F[:, :, 0].copy() if shared else self._F,
            g=self._true.g,
        )

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        options = dict(options or {})
        unknown = set(options) - {"task", "duration", "initial_state", "reset_mask"}
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; allowed: task, duration, initial_state, reset_mask"
            )
        mask = options.pop("reset_mask", None)
        if self.task_sampler is not None and {"task", "initial_state"} & set(options):
            raise ValueError("reset options task and initial_state do not apply with a task_sampler")
        if options:
            self._set_task(
                options.get("task", self.task),
                options.get("duration", self.duration),
                options.get("initial_state", self.initial_state),
            )
        ids = np.arange(self.num_envs) if mask is None else self._ids(np.asarray(mask, dtype=bool))
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, (int, np.integer)) else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or a list of {self.num_envs} seeds, got {seed!r}")
            self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
            for i in ids:
                if seeds[i] is not None:
                    self.np_randoms[i] = seeding.np_random(int(seeds[i]))[0]
        self._reset_envs(ids)
        self._needs_reset = False
        self._autoreset[ids] = False  # as SyncVectorEnv: a masked reset keeps the others' pending autoresets
        self.just_reset = np.zeros(self.num_envs, dtype=bool)
        self.just_reset[ids] = True
        obs = self._observe().T
        self._obs[ids] = obs[ids]
        return self._obs.copy(), self._info(np.zeros(self.num_envs, dtype=np.int64))

    def _reset_envs(self, ids: NDArray[np.intp]) -> None:
        """Put the vehicles ``ids`` at their start (t = 0), restoring params, effectiveness and wrenches."""
        if len(ids) == 0:
            return
        self._effectiveness[:, ids] = 1.0
        self._apply_params(self._reset_params, ids)
        for f, t in self._wrench_sources.values():
            f[:, ids] = 0.0
            t[:, ids] = 0.0
        self._ext_f[:, ids] = 0.0
        self._ext_t[:, ids] = 0.0
        self._place_at_start(ids)
        self._n_clipped[ids] = 0
        self._steps[ids] = 0

    def _check_actions(self, actions: ArrayLike) -> Array:
        a = np.asarray(actions, dtype=np.float64)
        n = self.params.n_rotors
        if a.shape != (self.num_envs, n):
            raise ValueError(f"actions must have shape ({self.num_envs}, {n}), got {a.shape}")
        if not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(a)).tolist()
            raise ValueError(f"actions must be finite; entries (env, rotor) {bad[:10]} are NaN or inf")
        return a

    def step(self, actions: ArrayLike):
        if self._needs_reset:
            raise RuntimeError("call reset() before step()")
        a = self._check_actions(actions)
        if self.action_mode == "speeds":
            cmd = np.clip(a.T, 0.0, self._omega_max, out=np.empty(a.shape[::-1]))  # (n, N), rows contiguous
            clipped = a.min() < 0.0 or a.max() > self._omega_max
            self._n_clipped = np.count_nonzero(cmd != a.T, axis=0) if clipped else np.zeros(len(a), np.int64)
        else:
            result = self.allocator.wrench_to_speeds(a)  # (N, 6) wrenches -> (N, 6) speeds
            cmd, self._n_clipped = result.speeds.T.copy(), np.count_nonzero(result.saturated, axis=1)
        done = self._autoreset
        any_done = bool(done.any())
        if any_done:
            cmd[:, done] = self._command[:, done]
        self._command = cmd
        s = self._state
        control_step(
            s, cmd, self._model, self._ext_f, self._ext_t, self.physics_dt, self.substeps, self.engine == "numba"
        )
        self._steps += 1
        o = self._observe()  # (30, N): one row per observation entry
        finite = None if np.isfinite(o.sum()) else np.isfinite(o).all(axis=0)  # a finite sum: every entry is finite
        tilt, out, impact, took_off = crash_flags(
            o[0], o[1], o[2], o[3], o[4], self._bounds_l, self.max_tilt, self._took_off
        )
        self._took_off = took_off
        codes = crash_codes(tilt, out, impact)
        if finite is not None and not finite.all():
            codes[~finite] = NUMERICAL
            o[:, ~finite] = self._obs[~finite].T
        terminated = codes > 0
        reward = tracking_reward(o, s.rotor_speeds, self._hover_speed, self._omega_max, self.reward_weights, terminated)
        truncated = ~terminated & (self._steps >= self._max_steps)
        obs = o.T.copy()  # (N, 30)
        if any_done:  # NEXT_STEP autoreset: these vehicles start over instead
            ids = np.flatnonzero(done)
            self._reset_envs(ids)
            obs[ids] = self._observe().T[ids]
            reward[ids] = 0.0
            terminated[ids] = truncated[ids] = False
            codes[ids] = 0
        self.just_reset = done.copy()
        self._autoreset = terminated | truncated
        self._obs = obs  # stands in for a later non-finite observation: the caller gets a copy
        return obs.copy(), reward, terminated, truncated, self._info(codes)

    # ------------------------------------------------------------------ helpers
    def _observe(self) -> Array:
        """The observations, component-first (30, N) (rows contiguous for the reward and termination kernels)."""
        s = self._state
        phi, theta, psi = self._euler()
        p, q, rr = s.omega_body
        obs = np.empty((OBS_SIZE, self.num_envs))
        obs[0:3] = s.position
        obs[3], obs[4], obs[5] = phi, theta, psi
        obs[6:9] = s.velocity
        obs[9], obs[10], obs[11] = euler_rates_from_body_components(phi, theta, p, q, rr)
        ref = self._reference()
        obs[12:] = ref[:, None] if ref.ndim == 1 else ref.T
        return obs

    def _info(self, codes: NDArray[np.int64]) -> dict[str, Any]:
        crashed = codes > 0
        info: dict[str, Any] = {
            "sim_time": self._steps * self.control_dt,
            "rotor_speeds": self._state.rotor_speeds.copy().T,  # (N, n) views of fresh copies (fast)
            "rotor_commands": self._command.copy().T,
            "thrusts": self._state.thrusts.copy().T,
            "n_clipped": self._n_clipped.copy(),
            "crashed": crashed,
            "crash_reason": _REASONS[codes],
        }
        everyone = np.ones(self.num_envs, dtype=bool)
        info.update({f"_{k}": everyone for k in list(info)})
        return info

    @property
    def np_random(self) -> np.random.Generator:
        """The batch's own generator (seeded with the first vehicle's seed); per-vehicle: :attr:`np_randoms`."""
        if self._np_random is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self._np_random = value
