"""``TiltedHexarotorVectorEnv``: N tilted hexarotors in arrays, a ``gymnasium.vector.VectorEnv``.

The same model as :class:`~hexa_gym.envs.tilted_hexarotor.TiltedHexarotorEnv` (rotor lag, thrust, drag
torque, allocation from the geometry, gravity, observation, reward, termination, truncation), integrated by
:mod:`hexa_gym.vector.engine` instead of PyBullet. See the documentation page "Many vehicles" (docs/vector.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.kinematics import euler_from_matrix, euler_rates_from_body_components, matrix_from_quaternion
from hexa_gym.model.motor import motor_decays
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, DEFAULT_PHYSICS_HZ, HexarotorParams
from hexa_gym.protocol import HEXA_GYM_LAYOUT
from hexa_gym.task import observation as layout
from hexa_gym.task.actions import action_space, batch_rotor_commands, check_actions
from hexa_gym.task.episodes import TaskSampler, VehicleTasks, check_reset_mask, reset_seeds
from hexa_gym.task.info import vector_info
from hexa_gym.task.reward import RewardWeights, tracking_reward
from hexa_gym.task.settings import CLOSED, DEFAULT_BOUNDS, EnvSettings, nominal_params
from hexa_gym.task.termination import NUMERICAL, REASONS, crash_codes, crash_flags
from hexa_gym.task.trajectories import Trajectory
from hexa_gym.validation import integer
from hexa_gym.vector.engine import HAVE_NUMBA, BatchModel, BatchState, _numba, control_step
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
    compute_rewards = True
    """Set it False on an env whose rewards nobody reads (an evaluation): ``step`` then returns zeros for them
    without evaluating :func:`~hexa_gym.task.reward.tracking_reward` (about 20 us a step for 29 vehicles)."""

    def __init__(
        self,
        num_envs: int = 1,
        task: Trajectory | None = None,
        duration: float = 10.0,
        initial_state: str | dict[str, Any] = "air",
        physics_hz: int = DEFAULT_PHYSICS_HZ,
        control_hz: int = DEFAULT_CONTROL_HZ,
        params: HexarotorParams | None = None,
        true_params: HexarotorParams | Sequence[HexarotorParams] | BatchParams | None = None,
        action_mode: str = "speeds",
        render_mode: str | None = None,
        reward_weights: RewardWeights | None = None,
        max_tilt_deg: float = 60.0,
        bounds: tuple[tuple[float, float], ...] = DEFAULT_BOUNDS,
        init_noise: tuple[float, float] = (0.0, 0.0),
        engine: str = "auto",
        task_sampler: TaskSampler | None = None,
    ) -> None:
        self.closed = True  # until built: close() of a half-built env does nothing
        if not (isinstance(engine, str) and engine in ("auto", "numpy", "numba")):
            raise ValueError(f"engine must be 'auto', 'numpy' or 'numba', got {engine!r}")
        if engine == "numba" and not HAVE_NUMBA:
            raise ValueError("engine='numba' needs numba (pip install numba); use 'numpy' or 'auto'")
        self.engine = "numba" if engine == "numba" or (engine == "auto" and HAVE_NUMBA) else "numpy"
        self.num_envs = N = integer("num_envs", num_envs, 1, 2**31 - 1)
        # the checks and derived values of the single env (hexa_gym.task.settings); this engine does not render
        cfg = EnvSettings(
            physics_hz, control_hz, action_mode, render_mode, max_tilt_deg, bounds, init_noise, reward_weights, ()
        )
        self.params, self.allocator = nominal_params(params)  # nominal: the action space and the wrench mixer
        cfg.publish(self)
        self._omega_max = float(self.params.omega_max)
        self._init_tasks(task, duration, initial_state, task_sampler)

        self.single_action_space = action_space(self.params, self.action_mode)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (layout.OBS_SIZE,), np.float64)
        self.action_space = batch_space(self.single_action_space, N)
        self.observation_space = batch_space(self.single_observation_space, N)

        self._reset_params = self._as_batch(self.params if true_params is None else true_params)
        self._state = BatchState.zeros(N, self.params.n_rotors)
        self._wrench_sources: dict[str, tuple[Array, Array]] = {}
        self.just_reset = np.zeros(N, dtype=bool)
        self._obs = np.zeros((N, layout.OBS_SIZE))
        self.np_randoms = [seeding.np_random()[0] for _ in range(N)]
        self._apply_params(self._reset_params, np.arange(N), first=True)
        self.closed = False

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
            self._F = allocation_matrices(batch).transpose(1, 2, 0).copy()  # (6, n, N)
            up, down = (np.asarray(d, float) for d in motor_decays(self.physics_dt, batch.tau_up, batch.tau_down))
            self._model = BatchModel(
                batch.mass.copy(), batch.inertia.T.copy(), batch.k_f.copy(), up, down, self._F, batch.g
            )
            self._hover_speed = batch.hover_speed
        else:
            sub = batch if batch.num_envs == len(ids) else batch.select(ids)
            self._true = self._true.assigned(ids, sub)
            m = self._model
            m.mass[ids], m.inertia[:, ids], m.k_f[ids] = sub.mass, sub.inertia.T, sub.k_f
            m.decay_up[ids], m.decay_down[ids] = motor_decays(self.physics_dt, sub.tau_up, sub.tau_down)
            self._F[:, :, ids] = allocation_matrices(sub).transpose(1, 2, 0)
            self._hover_speed[ids] = sub.hover_speed
        shared = bool(np.all(self._F == self._F[:, :, :1]))
        self._model.allocation = self._F[:, :, 0].copy() if shared else self._F

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        """Reset every vehicle, or those of ``options["reset_mask"]`` (an (N,) bool array). The first reset, and
        any reset while a vehicle has never been reset, must include those vehicles (``ValueError`` otherwise):
        a vehicle is only stepped from a start."""
        self._require_open()
        options = dict(options or {})
        unknown = set(options) - {"task", "duration", "initial_state", "reset_mask"}
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; allowed: task, duration, initial_state, reset_mask"
            )
        mask = options.pop("reset_mask", None)
        if self.task_sampler is not None and {"task", "initial_state"} & set(options):
            raise ValueError("reset options task and initial_state do not apply with a task_sampler")
        s = self._state
        if mask is None:
            ids = np.arange(self.num_envs)
        else:
            m = check_reset_mask(mask, self.num_envs)
            never = np.flatnonzero(~m & ~s.ever_reset)
            if len(never):
                raise ValueError(
                    f"reset_mask leaves out vehicles {never[:10].tolist()}, which were never reset: the first reset "
                    "must include every vehicle (a vehicle is only stepped from a start)"
                )
            ids = np.flatnonzero(m)
        seeds = reset_seeds(seed, self.num_envs)
        if options:
            self._set_task(
                options.get("task", self.task),
                options.get("duration", self.duration),
                options.get("initial_state", self.initial_state),
            )
        if seeds is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
            for i in ids.tolist():
                if seeds[i] is not None:
                    self.np_randoms[i] = seeding.np_random(seeds[i])[0]
        self._reset_envs(ids)
        self._sum_wrench()
        s.autoreset[ids] = False  # as SyncVectorEnv: a masked reset keeps the others' pending autoresets
        self.just_reset = np.zeros(self.num_envs, dtype=bool)
        self.just_reset[ids] = True
        obs = self._observe().T
        self._obs[ids] = obs[ids]
        return self._obs.copy(), self._info(np.zeros(self.num_envs, dtype=np.int64))

    def _reset_envs(self, ids: NDArray[np.intp]) -> None:
        """Put the vehicles ``ids`` at their start (t = 0), restoring params, effectiveness and wrenches."""
        if len(ids) == 0:
            return
        s = self._state
        s.effectiveness[:, ids] = 1.0
        self._apply_params(self._reset_params, ids)
        for f, t in self._wrench_sources.values():
            f[:, ids] = 0.0
            t[:, ids] = 0.0
        s.force_world[:, ids] = 0.0
        s.torque_body[:, ids] = 0.0
        self._place_at_start(ids)
        s.n_clipped[ids] = 0
        s.saturated[ids] = False
        s.steps[ids] = 0
        s.ever_reset[ids] = True

    def step(self, actions: ArrayLike):
        s = self._state
        if self.closed or not s.ever_reset.all():
            self._require_open()
            raise RuntimeError("call reset() before step()")
        a = check_actions(actions, self.num_envs, self.single_action_space.shape[0])
        cmd, n_clipped, saturated = batch_rotor_commands(
            a, self.action_mode, self._omega_max, self.single_action_space, self.allocator
        )
        done = s.autoreset  # NEXT_STEP autoreset: these vehicles keep their command and start over after the step
        any_done = bool(done.any())
        if any_done:
            cmd[:, done] = s.command[:, done]
        s.command, s.n_clipped, s.saturated = cmd, n_clipped, saturated
        self._sum_wrench()
        control_step(s, self._model, self.physics_dt, self.substeps, self.engine == "numba")
        s.steps += 1
        o = self._observe()  # (30, N): one row per observation entry
        finite = None if np.isfinite(o.sum()) else np.isfinite(o).all(axis=0)  # a finite sum: every entry is finite
        x, y, z, phi, theta, _ = o[layout.X1]
        tilt, out, impact, s.took_off = crash_flags(x, y, z, phi, theta, self._bounds_l, self.max_tilt, s.took_off)
        codes = crash_codes(tilt, out, impact)
        if finite is not None and not finite.all():
            codes[~finite] = NUMERICAL
            o[:, ~finite] = self._obs[~finite].T
        terminated = codes > 0
        if self.compute_rewards:
            reward = tracking_reward(
                o, s.rotor_speeds, self._hover_speed, self._omega_max, self.reward_weights, terminated
            )
        else:
            reward = np.zeros(self.num_envs)
        truncated = ~terminated & (s.steps >= self._max_steps)
        obs = o.T.copy()  # (N, 30)
        if any_done:
            ids = np.flatnonzero(done)
            self._reset_envs(ids)
            obs[ids] = self._observe(ids).T
            reward[ids] = 0.0
            terminated[ids] = truncated[ids] = False
            codes[ids] = 0
        self.just_reset = done.copy()
        s.autoreset = terminated | truncated
        self._obs = obs  # stands in for a later non-finite observation: the caller gets a copy
        return obs.copy(), reward, terminated, truncated, self._info(codes)

    # ------------------------------------------------------------------ helpers
    def _observe(self, ids: NDArray[np.intp] | None = None) -> Array:
        """The observations, component-first (30, N) (rows contiguous for the reward and termination kernels); of
        the vehicles ``ids`` only, (30, len(ids)), when given."""
        s = self._state
        cols: Any = slice(None) if ids is None else ids
        obs = np.empty((layout.OBS_SIZE, self.num_envs if ids is None else len(ids)))
        obs[layout.POSITION] = s.position[:, cols]
        obs[layout.VELOCITY] = s.velocity[:, cols]
        if ids is None and self.engine == "numba":  # the same kernels, compiled: the single env's float arithmetic
            _numba.attitude_rows(s.quaternion, s.omega_body, obs, layout.EULER.start, layout.EULER_RATES.start)
        else:  # s.rotation() of those columns only
            phi, theta, psi = euler_from_matrix(matrix_from_quaternion(s.quaternion[:, cols]))
            obs[layout.EULER] = phi, theta, psi
            obs[layout.EULER_RATES] = euler_rates_from_body_components(phi, theta, *s.omega_body[:, cols])
        ref = self._reference()
        obs[layout.REF_POSE.start :] = ref[:, None] if ref.ndim == 1 else ref[cols].T
        return obs

    def _info(self, codes: NDArray[np.int64]) -> dict[str, Any]:
        s = self._state
        return vector_info(
            self.num_envs,
            sim_time=s.steps * self.control_dt,
            external_force_world=s.force_world.T.copy(),
            external_torque_body=s.torque_body.T.copy(),
            rotor_speeds=s.rotor_speeds.T.copy(),
            rotor_commands=s.command.T.copy(),
            thrusts=s.thrusts.T.copy(),
            saturated=s.saturated.copy(),
            n_clipped=s.n_clipped.copy(),
            crashed=codes > 0,
            crash_reason=_REASONS[codes],
        )

    def _require_open(self) -> None:
        if self.closed:
            raise RuntimeError(CLOSED)

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release (arrays only); ``step`` and ``reset`` raise from now on, as in the single env."""

    @property
    def np_random(self) -> np.random.Generator:
        """The batch's own generator (seeded with the first vehicle's seed); per-vehicle: :attr:`np_randoms`."""
        if self._np_random is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self._np_random = value
