"""``TiltedHexarotor-v0``: a passively tilted, fully actuated hexarotor in PyBullet.

Engine glue only: the math lives in :mod:`hexa_gym.allocation`, :mod:`hexa_gym.kinematics` and
:mod:`hexa_gym.params`, the observation layout in :mod:`hexa_gym.observation`, the wrapper
protocol in :mod:`hexa_gym.protocol`; the checked settings in :mod:`hexa_gym.envs.config`, the start
in :mod:`hexa_gym.envs.initial_state`, the reward in :mod:`hexa_gym.envs.reward` and the crash rule in
:mod:`hexa_gym.envs.termination`.
"""

from __future__ import annotations

import math
from importlib import resources
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import pybullet as p
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from hexa_gym.allocation import Allocator, allocation_matrix, geometry_from_params
from hexa_gym.envs import initial_state as start
from hexa_gym.envs.actions import action_space, check_action
from hexa_gym.envs.config import MAX_PHYSICS_HZ, EnvSettings, available_render_modes, display_available
from hexa_gym.envs.initial_state import GROUND_CLEARANCE
from hexa_gym.envs.reward import RewardWeights, tracking_reward
from hexa_gym.envs.termination import TAKE_OFF_HEIGHT, crash_flags, crash_reason
from hexa_gym.kinematics import euler_rate_matrix, matrix_from_quaternion
from hexa_gym.observation import OBS_SIZE
from hexa_gym.params import HexarotorParams
from hexa_gym.protocol import HEXA_GYM_LAYOUT, State
from hexa_gym.trajectories import Reference, Trajectory, reference_vector
from hexa_gym.validation import real_array
from hexa_gym.wrappers.host import WrenchRegistry, pybullet_true_state

__all__ = ["GROUND_CLEARANCE", "MAX_PHYSICS_HZ", "URDF_PATH", "TiltedHexarotorEnv", "display_available"]

Array = NDArray[np.float64]

URDF_PATH = str(resources.files("hexa_gym.envs") / "assets" / "tilted_hexarotor.urdf")


class TiltedHexarotorEnv(gym.Env):
    """A passively tilted hexarotor (the paper's airframe) that tracks a reference trajectory.

    ## Description
    Six rotors at ``k * 60 deg`` on arms of ``L = 0.215 m``, each tilted by ``(-1)^k * 20 deg``
    about its arm (paper eqs. 31-34, NOTES E4), so the airframe makes any body force and torque.
    Each rotor is a first-order lag from commanded to actual speed (``tau_up`` rising, ``tau_down``
    falling), gives a thrust ``k_f w^2`` along its tilted axis and a reaction torque ``sigma`` times that
    thrust. The net body wrench, plus the external wrench that wrappers set, is applied at every
    physics sub-step. PyBullet integrates the rigid body (no damping, no sleeping) over a ground plane.
    Rotor gyroscopic effects and aerodynamic drag are not modelled (add drag with ``DrydenWind``).

    ## Action space
    ``action_mode="speeds"`` (default): ``Box(0, omega_max, (6,), float32)``, rotor speed commands in
    rad/s. Commands outside the box (however large, if finite) are clipped and counted in
    ``info["n_clipped"]``.

    ``action_mode="wrench"``: ``Box(-w_max, w_max, (6,), float32)``, a body force (N) and torque (N m),
    clipped to the box, then allocated inside the env with the *nominal* params; ``info["saturated"]``
    flags clipped rotors.

    Any real dtype is accepted; NaN/inf raise ``ValueError``, complex, bool or str entries ``TypeError``.

    ## Observation space
    ``Box(-inf, inf, (30,), float64)``; see :mod:`hexa_gym.observation`:

    =======  =============================================  ==============
    index    content                                        unit
    =======  =============================================  ==============
    0-2      position x, y, z (world ENU, centre of mass)    m
    3-5      Euler angles phi, theta, psi (Z-Y-X, eq. 16)    rad
    6-8      velocity (world)                                m/s
    9-11     Euler angle rates                               rad/s
    12-17    reference pose                                  m, rad
    18-23    reference velocity                              m/s, rad/s
    24-29    reference acceleration                          m/s^2, rad/s^2
    =======  =============================================  ==============

    ## Rewards
    Per control step, with ``e_p``, ``e_eta`` (yaw wrapped) and ``e_v`` the position, attitude and velocity
    errors to the reference and ``u = (w - w_hover) / omega_max`` the normalised rotor speeds::

        r = alive - position |e_p| - attitude |e_eta| - velocity |e_v| - effort mean(u^2)

    minus ``crash`` on the step that crashes. Weights are a :class:`RewardWeights`.

    ## Episode end
    Terminated on a crash: ground contact after take-off (``"ground_impact"``), roll or pitch beyond
    ``max_tilt_deg`` (``"tilt"``), leaving ``bounds`` (``"out_of_bounds"``), or a non-finite engine state
    (``"numerical"``; the last finite observation is returned). Truncated when ``duration`` is reached.

    ## Arguments
    - ``task``: any object with ``sample(t) -> Reference`` (default ``Hover((0, 0, 1))``).
    - ``duration``: episode length in s (default 10).
    - ``initial_state``: ``"air"`` (at the task's pose at t = 0, rotors at hover speed), ``"ground"``
      (resting below the task's start, rotors stopped), or a dict with ``position``, ``euler``,
      ``velocity``, ``euler_rates`` and ``rotor_speeds`` (``"hover"``, ``"zero"`` or 6 values).
    - ``physics_hz`` / ``control_hz``: integer rates in Hz (default 1000 / 250); ``physics_hz`` is at most
      10 kHz and a multiple of ``control_hz``.
    - ``params``: the *true* :class:`~hexa_gym.params.HexarotorParams` (default Table 1, corrected).
    - ``action_mode``: ``"speeds"`` or ``"wrench"``.
    - ``render_mode``: ``None``, ``"human"`` (PyBullet GUI; ``RuntimeError`` where no display is reachable,
      and then ``metadata["render_modes"]`` lists only ``"rgb_array"``) or ``"rgb_array"``.
    - ``reward_weights`` (a :class:`RewardWeights` or a mapping of some of its fields), ``max_tilt_deg`` (default 60), ``bounds`` (``((xmin, xmax), (ymin, ymax),
      (zmin, zmax))`` in m, default +-10, +-10, (-1, 20)), ``init_noise`` (half-widths in m and rad of a
      uniform perturbation of the initial position and attitude, drawn from ``np_random``; default 0).

    ``reset(options=...)`` accepts ``task``, ``duration`` and ``initial_state``; they persist.

    Every argument is checked at construction (and each reset option at ``reset``): a bad value raises
    ``ValueError`` / ``TypeError`` naming it, a start below the ground or outside ``bounds`` included, and
    a task whose reference is not a finite :class:`~hexa_gym.trajectories.Reference` raises where it is
    sampled. After :meth:`close`, ``reset``, ``step``, ``true_state`` and ``render`` raise ``RuntimeError``.

    ## Wrapper protocol
    ``sim_time``, ``set_external_wrench``, ``clear_external_wrench``, ``external_wrench``,
    ``true_state``, ``true_params``, ``set_true_params``, ``rotor_effectiveness``,
    ``set_rotor_effectiveness`` (see :mod:`hexa_gym.protocol`).

    ## Version history
    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}
    observation_layout = HEXA_GYM_LAYOUT  # where x1, x2 are in the observation (for SensorNoise)

    def __init__(
        self,
        task: Trajectory | None = None,
        duration: float = 10.0,
        initial_state: str | dict[str, Any] = "air",
        physics_hz: int = 1000,
        control_hz: int = 250,
        params: HexarotorParams | None = None,
        action_mode: str = "speeds",
        render_mode: str | None = None,
        reward_weights: RewardWeights | None = None,
        max_tilt_deg: float = 60.0,
        bounds: tuple[tuple[float, float], ...] = ((-10.0, 10.0), (-10.0, 10.0), (-1.0, 20.0)),
        init_noise: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        self._client: int | None = None
        self._needs_reset = True
        cfg = EnvSettings(
            physics_hz, control_hz, action_mode, render_mode, max_tilt_deg, bounds, init_noise, reward_weights
        )
        # Render modes this machine can open (Gymnasium's check_env opens each listed one).
        self.metadata = {**type(self).metadata, "render_modes": available_render_modes()}
        if params is None:
            params = HexarotorParams()
        if not isinstance(params, HexarotorParams):
            raise TypeError(f"params must be a HexarotorParams, got {type(params).__name__}")
        self.settings = cfg
        self.physics_hz, self.control_hz, self.substeps = cfg.physics_hz, cfg.control_hz, cfg.substeps
        self.physics_dt, self.control_dt = cfg.physics_dt, cfg.control_dt
        self.action_mode, self.render_mode = cfg.action_mode, cfg.render_mode
        self.reward_weights, self.max_tilt = cfg.reward_weights, cfg.max_tilt
        self.bounds, self.init_noise = cfg.bounds, cfg.init_noise
        self._bounds_l = cfg.bounds_list  # plain floats for the per-step check

        self.params = params  # nominal: what controllers and the wrench mixer are told
        try:
            self.allocator = Allocator(params)
        except ValueError as exc:
            raise ValueError(f"params give no usable wrench allocation (arm_length, alpha_deg): {exc}") from None
        self._set_task(task, duration, initial_state)

        self._n = n = params.n_rotors
        self.action_space = action_space(params, self.action_mode)
        # (low, high) per axis as plain floats: wrench commands are clipped to the box before allocation
        self._wrench_box = list(zip(self.action_space.low.tolist(), self.action_space.high.tolist()))
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS_SIZE,), np.float64)

        self._client = p.connect(p.GUI if self.render_mode == "human" else p.DIRECT)
        cid = self._client
        p.setGravity(0.0, 0.0, -params.g, physicsClientId=cid)
        p.setTimeStep(self.physics_dt, physicsClientId=cid)
        plane_shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        self._plane = p.createMultiBody(0.0, plane_shape, physicsClientId=cid)
        self._body = p.loadURDF(URDF_PATH, [0.0, 0.0, 1.0], physicsClientId=cid)
        self._engine_params: HexarotorParams | None = None
        self._apply_true_params(params)
        self._effectiveness = np.ones(n)
        self._wrenches = WrenchRegistry()
        self._ext = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # its sum as plain floats: force_world (N), torque_body (N m)
        self._time = 0.0
        self._steps = 0
        self._w: list[float] = [0.0] * n  # actual rotor speeds, rad/s
        self._thrust: list[float] = [0.0] * n  # N
        self._omega_max = float(params.omega_max)
        self._no_saturation = np.zeros(n, dtype=bool)
        self._ref_cache: tuple[Reference | None, Array] = (None, np.zeros(18))
        self._obs = np.zeros(OBS_SIZE)
        self._pose: tuple | None = None  # (position, quaternion) of the last engine read

    # ------------------------------------------------------------------ configuration
    def _set_task(self, task: Trajectory | None, duration: float, initial_state: str | dict[str, Any]) -> None:
        """Check and store the task, duration and start (checked now rather than at ``reset()``)."""
        self.task, self.duration = start.check_episode(task, duration, initial_state, self.params, self._bounds_l)
        self.initial_state = initial_state
        steps = self.duration * self.control_hz
        self._max_steps = max(1, round(steps)) if steps < 2.0**62 else math.inf  # 1e306 s: never truncates

    def _apply_true_params(self, params: HexarotorParams) -> None:
        """Push ``params`` into the engine and the rotor model (the protocol's ``set_true_params``)."""
        if params.n_rotors != self.params.n_rotors:
            raise ValueError(f"true params must keep n_rotors = {self.params.n_rotors}, got {params.n_rotors}")
        if params == self._engine_params:
            return
        p.changeDynamics(
            self._body,
            -1,
            mass=params.mass,
            localInertiaDiagonal=list(params.inertia),
            linearDamping=0.0,
            angularDamping=0.0,
            activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING,
            physicsClientId=self._client,
        )
        self._F = allocation_matrix(geometry_from_params(params))  # thrusts (N) -> body wrench, (6, n)
        self._k_f = params.k_f
        self._decay_up = math.exp(-self.physics_dt / params.tau_up)
        self._decay_down = math.exp(-self.physics_dt / params.tau_down)
        self._hover_speed = params.hover_speed
        self._engine_params = params
        self._gain = (self._k_f * getattr(self, "_effectiveness", np.ones(params.n_rotors))).tolist()

    # ------------------------------------------------------------------ wrapper protocol
    @property
    def sim_time(self) -> float:
        """Simulated time in s since the last reset."""
        return self._time

    @property
    def true_params(self) -> HexarotorParams:
        """The params the engine simulates now (may differ from the nominal ``params``)."""
        assert self._engine_params is not None
        return self._engine_params

    def set_true_params(self, params: HexarotorParams) -> None:
        """Change the simulated airframe until the next reset. Controllers keep ``params``."""
        if not isinstance(params, HexarotorParams):
            raise TypeError(f"params must be a HexarotorParams, got {type(params).__name__}")
        self._require_open()
        self._apply_true_params(params)

    @property
    def rotor_effectiveness(self) -> Array:
        """Per-rotor thrust factor in [0, 1], shape (n,)."""
        return self._effectiveness.copy()

    def set_rotor_effectiveness(self, values: ArrayLike) -> None:
        """Scale each rotor's thrust (and drag torque) by a factor in [0, 1] until the next reset."""
        n = self.params.n_rotors
        v = real_array("rotor effectiveness", values)
        if v.shape != (n,) or np.any(v < 0) or np.any(v > 1):
            raise ValueError(f"rotor effectiveness must be {n} values in [0, 1], got {values!r}")
        self._effectiveness = v.copy()
        self._gain = (self._k_f * v).tolist()

    def set_external_wrench(
        self, source: str, force_world: ArrayLike = (0, 0, 0), torque_body: ArrayLike = (0, 0, 0)
    ) -> None:
        """Set the external force (N, world frame) and torque (N m, body frame) from ``source``.

        It persists until this source sets it again or :meth:`clear_external_wrench`; the wrenches of
        different sources add up (a :class:`~hexa_gym.wrappers.host.WrenchRegistry`).
        """
        self._wrenches.set(source, force_world, torque_body)
        self._sum_wrench()

    def clear_external_wrench(self, source: str | None = None) -> None:
        """Remove the wrench of ``source``, or of every source when ``source`` is None."""
        self._wrenches.clear(source)
        if source is None:
            self._ext = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        else:
            self._sum_wrench()

    def _sum_wrench(self) -> None:
        force, torque = self._wrenches.total
        self._ext = (*force.tolist(), *torque.tolist())

    @property
    def external_wrench(self) -> tuple[Array, Array]:
        """Summed external ``(force_world N, torque_body N m)``."""
        return self._wrenches.total

    @property
    def true_state(self) -> State:
        """The true body state (no sensor noise)."""
        self._require_open()
        return pybullet_true_state(self._body, self._client)

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Array, dict[str, Any]]:
        self._require_open()
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"task", "duration", "initial_state"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; allowed: task, duration, initial_state")
        if options:
            self._set_task(
                options.get("task", self.task),
                options.get("duration", self.duration),
                options.get("initial_state", self.initial_state),
            )
        self._apply_true_params(self.params)
        self._effectiveness = np.ones(self._n)
        self._gain = [self._k_f] * self._n
        self.clear_external_wrench()
        self._time = 0.0
        self._steps = 0

        ref = self.task.sample(0.0)
        if ref is not self._ref_cache[0]:  # a new reference: check it before it moves the body
            reference_vector(ref, 0.0)
        init = start.resolve(
            self.initial_state, ref, self.true_params.hover_speed, self.params.n_rotors, self.params.omega_max
        )
        init = start.perturb(init, self.init_noise, self.np_random)
        position, euler, velocity, euler_rates = init.position, init.euler, init.velocity, init.euler_rates
        cid = self._client
        quat = p.getQuaternionFromEuler(euler.tolist())
        R = np.array(matrix_from_quaternion(quat)).reshape(3, 3)
        omega_world = R @ (euler_rate_matrix(euler) @ euler_rates)
        p.resetBasePositionAndOrientation(self._body, position.tolist(), quat, physicsClientId=cid)
        p.resetBaseVelocity(self._body, velocity.tolist(), omega_world.tolist(), physicsClientId=cid)
        self._w = [float(v) for v in init.rotor_speeds]
        self._thrust = [g * v * v for g, v in zip(self._gain, self._w)]
        self._took_off = position[2] > TAKE_OFF_HEIGHT
        self._needs_reset = False
        self._last_cmd = list(self._w)
        self._n_clipped = 0
        self._saturated = self._no_saturation
        self._obs = self._observe(ref)
        if not (math.isfinite(sum(self._obs.tolist())) or np.isfinite(self._obs).all()):
            self._needs_reset = True
            raise ValueError(
                f"initial_state {self.initial_state!r} gives a non-finite start in the engine "
                f"(velocity or euler_rates too large): {self._obs[:12].tolist()}"
            )
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), self._info(crashed=False, reason=None)

    def step(self, action: ArrayLike) -> tuple[Array, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            self._require_open()
            raise RuntimeError("call reset() before step() (and after an episode ends)")
        a = check_action(action, self._n, self.action_mode)
        if self.action_mode == "speeds":
            omega_max = self._omega_max
            cmd_l = [0.0 if v < 0.0 else (omega_max if v > omega_max else v) for v in a]
            n_clipped = 0 if cmd_l == a else sum(c != v for c, v in zip(cmd_l, a))
        else:  # prioritised, saturation-aware allocation (hexa_gym.allocation)
            a = [lo if v < lo else (hi if v > hi else v) for v, (lo, hi) in zip(a, self._wrench_box)]  # no overflow
            cmd_l = self.allocator.wrench_to_speeds(np.array(a)).speeds.tolist()
            n_clipped = sum(1 for v in cmd_l if v <= 0.0 or v >= self._omega_max)
        # honest saturation: a rotor whose command sits at 0 or w_max, whoever clipped it
        if min(cmd_l) > 0.0 and max(cmd_l) < self._omega_max:
            saturated = self._no_saturation
        else:
            saturated = np.array([v <= 0.0 or v >= self._omega_max for v in cmd_l])
        self._last_cmd, self._n_clipped, self._saturated = cmd_l, n_clipped, saturated

        cid, body = self._client, self._body
        w = self._w
        gain = self._gain
        up, down = self._decay_up, self._decay_down
        F = self._F
        ext = self._ext
        n = len(w)
        pose = self._pose  # read at the end of the last step (or reset): the body has not moved since
        for _ in range(self.substeps):
            # First-order motor lag, exact for a held command: w <- c + (w - c) exp(-dt / tau).
            thrust = [0.0] * n
            for i in range(n):
                c = cmd_l[i]
                wi = c + (w[i] - c) * (up if c > w[i] else down)
                w[i] = wi
                thrust[i] = gain[i] * wi * wi
            fx, fy, fz, tx, ty, tz = (F @ thrust).tolist()  # body wrench (N, N m)
            pos, quat = pose if pose is not None else p.getBasePositionAndOrientation(body, physicsClientId=cid)
            pose = None
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = matrix_from_quaternion(quat)
            tx += ext[3]
            ty += ext[4]
            tz += ext[5]
            force = (
                r00 * fx + r01 * fy + r02 * fz + ext[0],
                r10 * fx + r11 * fy + r12 * fz + ext[1],
                r20 * fx + r21 * fy + r22 * fz + ext[2],
            )
            torque = (r00 * tx + r01 * ty + r02 * tz, r10 * tx + r11 * ty + r12 * tz, r20 * tx + r21 * ty + r22 * tz)
            p.applyExternalForce(body, -1, force, pos, p.WORLD_FRAME, physicsClientId=cid)
            p.applyExternalTorque(body, -1, torque, p.WORLD_FRAME, physicsClientId=cid)
            p.stepSimulation(physicsClientId=cid)
        self._w = w
        self._thrust = thrust
        self._steps += 1
        self._time = self._steps * self.control_dt

        ref = self.task.sample(self._time)  # checked in _observe when it changes
        obs = self._observe(ref)
        values = obs.tolist()
        if not math.isfinite(sum(values)):
            reason, obs = "numerical", self._obs.copy()
            values = obs.tolist()
        else:
            tilt, out, impact, self._took_off = crash_flags(*values[:5], self._bounds_l, self.max_tilt, self._took_off)
            reason = crash_reason(tilt, out, impact)
        crashed = reason is not None
        self._obs = obs
        reward = tracking_reward(values, self._w, self._hover_speed, self._omega_max, self.reward_weights, crashed)
        truncated = (not crashed) and self._steps >= self._max_steps
        if crashed or truncated:
            self._needs_reset = True
        if self.render_mode == "human":
            self.render()
        return obs, reward, crashed, truncated, self._info(crashed, reason)

    # ------------------------------------------------------------------ helpers
    def _observe(self, ref: Reference) -> Array:
        """Read the engine state and build the observation (pure-float math: this is the hot path)."""
        self._pose = pos, quat = p.getBasePositionAndOrientation(self._body, physicsClientId=self._client)
        vel, ang = p.getBaseVelocity(self._body, physicsClientId=self._client)
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = matrix_from_quaternion(quat)
        phi = math.atan2(r21, r22)
        theta = -math.asin(max(-1.0, min(1.0, r20)))
        psi = math.atan2(r10, r00)
        # body rates = R^T omega_world, then eta_dot = Omega(eta)^-1 omega_body (eq. 18's Omega)
        wx, wy, wz = ang
        bp = r00 * wx + r10 * wy + r20 * wz
        bq = r01 * wx + r11 * wy + r21 * wz
        br = r02 * wx + r12 * wy + r22 * wz
        sf, cf = math.sin(phi), math.cos(phi)
        ct = math.cos(theta)
        k = (bq * sf + br * cf) / (ct if abs(ct) > 1e-9 else 1e-9)
        cached, ref18 = self._ref_cache
        if ref is not cached:
            ref18 = reference_vector(ref, self._time)
            self._ref_cache = (ref, ref18)
        obs = np.empty(OBS_SIZE)
        obs[:12] = (*pos, phi, theta, psi, *vel, bp + k * math.sin(theta), bq * cf - br * sf, k)
        obs[12:] = ref18
        return obs

    def _info(self, crashed: bool, reason: str | None) -> dict[str, Any]:
        ext = self._ext
        return {
            "sim_time": self._time,
            "external_force_world": np.array(ext[:3]),
            "external_torque_body": np.array(ext[3:]),
            "rotor_speeds": np.array(self._w),
            "rotor_commands": np.array(self._last_cmd),
            "thrusts": np.array(self._thrust),
            "saturated": self._saturated.copy(),
            "n_clipped": self._n_clipped,
            "crashed": crashed,
            "crash_reason": reason,
        }

    def render(self) -> NDArray[np.uint8] | None:
        self._require_open()
        if self.render_mode != "rgb_array":
            return None
        pos, _ = p.getBasePositionAndOrientation(self._body, physicsClientId=self._client)
        view = p.computeViewMatrixFromYawPitchRoll(pos, 2.0, 45.0, -25.0, 0.0, 2, physicsClientId=self._client)
        proj = p.computeProjectionMatrixFOV(60.0, 4.0 / 3.0, 0.05, 50.0, physicsClientId=self._client)
        width, height = 320, 240
        _, _, rgba, _, _ = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=self._client
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]

    @property
    def client_id(self) -> int | None:
        """PyBullet client id of this env (None once closed)."""
        return self._client

    def _require_open(self) -> None:
        if self._client is None:
            raise RuntimeError("env is closed: make a new one (close() released its PyBullet client)")

    def close(self) -> None:
        self._needs_reset = True  # step() after close() raises "env is closed"
        if self._client is not None:
            if p.isConnected(physicsClientId=self._client):
                p.disconnect(physicsClientId=self._client)
            self._client = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
