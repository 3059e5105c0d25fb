"""``TiltedHexarotor-v0``: a passively tilted, fully actuated hexarotor in PyBullet.

Engine glue only: the math lives in :mod:`hexa_gym.allocation`, :mod:`hexa_gym.kinematics` and
:mod:`hexa_gym.params`, the observation layout in :mod:`hexa_gym.observation`, and the wrapper
protocol in :mod:`hexa_gym.protocol`.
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
from hexa_gym.envs.initial_state import GROUND_CLEARANCE
from hexa_gym.envs.reward import RewardWeights, tracking_reward
from hexa_gym.kinematics import (
    euler_from_rotation,
    euler_rate_matrix,
    euler_rates_from_body_rates,
    matrix_from_quaternion,
)
from hexa_gym.observation import OBS_SIZE
from hexa_gym.params import HexarotorParams
from hexa_gym.protocol import HEXA_GYM_LAYOUT, State
from hexa_gym.trajectories import Hover, Reference, Trajectory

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
    rad/s. Commands outside the box are clipped and counted in ``info["n_clipped"]``.

    ``action_mode="wrench"``: ``Box(-w_max, w_max, (6,), float32)``, a body force (N) and torque (N m),
    allocated inside the env with the *nominal* params; ``info["saturated"]`` flags clipped rotors.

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
    - ``physics_hz`` / ``control_hz``: rates in Hz (default 1000 / 250); ``physics_hz`` must be a
      multiple of ``control_hz``.
    - ``params``: the *true* :class:`~hexa_gym.params.HexarotorParams` (default Table 1, corrected).
    - ``action_mode``: ``"speeds"`` or ``"wrench"``.
    - ``render_mode``: ``None``, ``"human"`` (PyBullet GUI) or ``"rgb_array"``.
    - ``reward_weights``, ``max_tilt_deg`` (default 60), ``bounds`` (``((xmin, xmax), (ymin, ymax),
      (zmin, zmax))`` in m, default +-10, +-10, (-1, 20)), ``init_noise`` (half-widths in m and rad of a
      uniform perturbation of the initial position and attitude, drawn from ``np_random``; default 0).

    ``reset(options=...)`` accepts ``task``, ``duration`` and ``initial_state``; they persist.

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
        for name, rate in (("physics_hz", physics_hz), ("control_hz", control_hz)):
            if not (isinstance(rate, (int, np.integer)) and rate > 0):
                raise ValueError(f"{name} must be a positive integer in Hz, got {rate!r}")
        if physics_hz % control_hz != 0:
            raise ValueError(
                f"physics_hz ({physics_hz}) must be a multiple of control_hz ({control_hz}), "
                f"e.g. control_hz in {[d for d in range(1, physics_hz + 1) if physics_hz % d == 0][-6:]}"
            )
        if action_mode not in ("speeds", "wrench"):
            raise ValueError(f"action_mode must be 'speeds' or 'wrench', got {action_mode!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None, 'human' or 'rgb_array', got {render_mode!r}")
        if params is None:
            params = HexarotorParams()
        if not isinstance(params, HexarotorParams):
            raise TypeError(f"params must be a HexarotorParams, got {type(params).__name__}")
        if not (math.isfinite(max_tilt_deg) and 0.0 < max_tilt_deg <= 90.0):
            raise ValueError(f"max_tilt_deg must be in (0, 90] deg, got {max_tilt_deg!r}")
        self.bounds = np.asarray(bounds, dtype=float)
        if self.bounds.shape != (3, 2) or not np.all(self.bounds[:, 0] < self.bounds[:, 1]):
            raise ValueError(
                f"bounds must be ((xmin, xmax), (ymin, ymax), (zmin, zmax)) with min < max, got {bounds!r}"
            )
        self._bounds_l = self.bounds.tolist()  # plain floats for the per-step check
        noise = np.asarray(init_noise, dtype=float)
        if noise.shape != (2,) or not np.all(np.isfinite(noise)) or np.any(noise < 0):
            raise ValueError(f"init_noise must be two numbers >= 0 (m, rad), got {init_noise!r}")

        self.params = params  # nominal: what controllers and the wrench mixer are told
        self.allocator = Allocator(params)
        self.physics_hz = int(physics_hz)
        self.control_hz = int(control_hz)
        self.physics_dt = 1.0 / self.physics_hz
        self.control_dt = 1.0 / self.control_hz
        self.substeps = self.physics_hz // self.control_hz
        self.action_mode = action_mode
        self.render_mode = render_mode
        self.reward_weights = reward_weights or RewardWeights()
        self.max_tilt = math.radians(max_tilt_deg)
        self.init_noise = noise
        self._set_task(task, duration, initial_state)

        n = params.n_rotors
        if action_mode == "speeds":
            self.action_space = spaces.Box(0.0, params.omega_max, (n,), np.float32)
        else:
            f_max = n * params.max_thrust
            t_max = f_max * (params.arm_length + params.sigma)
            high = np.array([f_max] * 3 + [t_max] * 3, dtype=np.float32)
            self.action_space = spaces.Box(-high, high, dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS_SIZE,), np.float64)

        self._client = p.connect(p.GUI if render_mode == "human" else p.DIRECT)
        cid = self._client
        p.setGravity(0.0, 0.0, -params.g, physicsClientId=cid)
        p.setTimeStep(self.physics_dt, physicsClientId=cid)
        plane_shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        self._plane = p.createMultiBody(0.0, plane_shape, physicsClientId=cid)
        self._body = p.loadURDF(URDF_PATH, [0.0, 0.0, 1.0], physicsClientId=cid)
        self._engine_params: HexarotorParams | None = None
        self._apply_true_params(params)
        self._effectiveness = np.ones(n)
        self._wrench_sources: dict[str, tuple[Array, Array]] = {}
        self._ext = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # summed force_world (N) and torque_body (N m)
        self._time = 0.0
        self._steps = 0
        self._w: list[float] = [0.0] * n  # actual rotor speeds, rad/s
        self._thrust: list[float] = [0.0] * n  # N
        self._omega_max = float(params.omega_max)
        self._no_saturation = np.zeros(n, dtype=bool)
        self._ref_cache: tuple[Reference | None, Array] = (None, np.zeros(18))
        self._obs = np.zeros(OBS_SIZE)
        self._pose: tuple | None = None  # (position, quaternion) of the last engine read
        self._needs_reset = True

    # ------------------------------------------------------------------ configuration
    def _set_task(self, task: Trajectory | None, duration: float, initial_state: str | dict[str, Any]) -> None:
        if task is None:
            task = Hover((0.0, 0.0, 1.0))
        if not callable(getattr(task, "sample", None)):
            raise TypeError(f"task must have a sample(t) -> Reference method, got {type(task).__name__}")
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be a finite number of seconds > 0, got {duration!r}")
        start.check_spec(initial_state)
        self.task = task
        self.duration = float(duration)
        self.initial_state = initial_state
        self._max_steps = int(round(self.duration * self.control_hz))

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
        self._apply_true_params(params)

    @property
    def rotor_effectiveness(self) -> Array:
        """Per-rotor thrust factor in [0, 1], shape (n,)."""
        return self._effectiveness.copy()

    def set_rotor_effectiveness(self, values: ArrayLike) -> None:
        """Scale each rotor's thrust (and drag torque) by a factor in [0, 1] until the next reset."""
        v = np.asarray(values, dtype=float)
        n = self.params.n_rotors
        if v.shape != (n,) or not np.all(np.isfinite(v)) or np.any(v < 0) or np.any(v > 1):
            raise ValueError(f"rotor effectiveness must be {n} values in [0, 1], got {values!r}")
        self._effectiveness = v.copy()
        self._gain = (self._k_f * v).tolist()

    def set_external_wrench(
        self, source: str, force_world: ArrayLike = (0, 0, 0), torque_body: ArrayLike = (0, 0, 0)
    ) -> None:
        """Set the external force (N, world frame) and torque (N m, body frame) from ``source``.

        It persists until this source sets it again or :meth:`clear_external_wrench`; the wrenches of
        different sources add up.
        """
        f = np.asarray(force_world, dtype=float).reshape(-1)
        t = np.asarray(torque_body, dtype=float).reshape(-1)
        if f.shape != (3,) or t.shape != (3,) or not (np.all(np.isfinite(f)) and np.all(np.isfinite(t))):
            raise ValueError(
                f"external wrench from {source!r} must be a finite force (3,) and torque (3,), got {force_world!r}, {torque_body!r}"
            )
        self._wrench_sources[str(source)] = (f, t)
        self._sum_wrench()

    def clear_external_wrench(self, source: str | None = None) -> None:
        """Remove the wrench of ``source``, or of every source when ``source`` is None."""
        if source is None:
            self._wrench_sources.clear()
        else:
            self._wrench_sources.pop(str(source), None)
        self._sum_wrench()

    def _sum_wrench(self) -> None:
        total = np.zeros(6)
        for f, t in self._wrench_sources.values():
            total[:3] += f
            total[3:] += t
        self._ext = tuple(total.tolist())

    @property
    def external_wrench(self) -> tuple[Array, Array]:
        """Summed external ``(force_world N, torque_body N m)``."""
        e = np.array(self._ext)
        return e[:3], e[3:]

    @property
    def true_state(self) -> State:
        """The true body state (no sensor noise)."""
        pos, quat = p.getBasePositionAndOrientation(self._body, physicsClientId=self._client)
        vel, ang = p.getBaseVelocity(self._body, physicsClientId=self._client)
        R = np.array(matrix_from_quaternion(quat)).reshape(3, 3)
        euler = euler_from_rotation(R)
        omega_b = R.T @ np.asarray(ang)
        return State(
            position=np.asarray(pos),
            euler=euler,
            velocity=np.asarray(vel),
            euler_rates=euler_rates_from_body_rates(euler, omega_b),
            angular_velocity_body=omega_b,
            rotation=R,
        )

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Array, dict[str, Any]]:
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
        self.set_rotor_effectiveness(np.ones(self.params.n_rotors))
        self.clear_external_wrench()
        self._time = 0.0
        self._steps = 0

        ref = self.task.sample(0.0)
        init = start.resolve(
            self.initial_state, ref, self.true_params.hover_speed, self.params.n_rotors, self.params.omega_max
        )
        position, euler, velocity, euler_rates, speeds = (
            init.position,
            init.euler,
            init.velocity,
            init.euler_rates,
            init.rotor_speeds,
        )
        if self.init_noise[0] > 0:
            position = position + self.np_random.uniform(-1, 1, 3) * self.init_noise[0]
        if self.init_noise[1] > 0:
            euler = euler + self.np_random.uniform(-1, 1, 3) * self.init_noise[1]
        cid = self._client
        quat = p.getQuaternionFromEuler(euler.tolist())
        R = np.array(matrix_from_quaternion(quat)).reshape(3, 3)
        omega_world = R @ (euler_rate_matrix(euler) @ euler_rates)
        p.resetBasePositionAndOrientation(self._body, position.tolist(), quat, physicsClientId=cid)
        p.resetBaseVelocity(self._body, velocity.tolist(), omega_world.tolist(), physicsClientId=cid)
        self._w = [float(v) for v in speeds]
        self._thrust = [g * v * v for g, v in zip(self._gain, self._w)]
        self._took_off = position[2] > GROUND_CLEARANCE + 0.1
        self._needs_reset = False
        self._last_cmd = list(self._w)
        self._n_clipped = 0
        self._saturated = self._no_saturation
        self._obs = self._observe(ref)
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), self._info(crashed=False, reason=None)

    def _check_action(self, action: ArrayLike) -> list[float]:
        """The action as a list of floats; ``ValueError`` for a wrong shape or a NaN/inf entry."""
        a = np.asarray(action, dtype=np.float64)
        n = self.params.n_rotors
        if a.shape != (n,):
            what = "rotor speeds in rad/s" if self.action_mode == "speeds" else "a body force (N) and torque (N m)"
            raise ValueError(f"action must have shape ({n},), {what}; got shape {a.shape}")
        values = a.tolist()
        if not math.isfinite(sum(values)):
            bad = np.flatnonzero(~np.isfinite(a)).tolist()
            raise ValueError(f"action must be finite; entries {bad} are NaN or inf: {values}")
        return values

    def step(self, action: ArrayLike) -> tuple[Array, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (and after an episode ends)")
        a = self._check_action(action)
        if self.action_mode == "speeds":
            omega_max = self._omega_max
            cmd_l = [0.0 if v < 0.0 else (omega_max if v > omega_max else v) for v in a]
            n_clipped = 0 if cmd_l == a else sum(c != v for c, v in zip(cmd_l, a))
        else:  # prioritised, saturation-aware allocation (hexa_gym.allocation)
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

        ref = self.task.sample(self._time)
        obs = self._observe(ref)
        values = obs.tolist()
        if not math.isfinite(sum(values)):
            reason, obs = "numerical", self._obs.copy()
            values = obs.tolist()
        else:
            reason = self._crash_reason(values)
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
            ref18 = np.concatenate([ref.pose, ref.velocity, ref.acceleration]).astype(np.float64)
            if ref18.shape != (18,):
                raise ValueError(f"the task's Reference must hold three (6,) arrays, got {ref!r}")
            self._ref_cache = (ref, ref18)
        obs = np.empty(OBS_SIZE)
        obs[:12] = (*pos, phi, theta, psi, *vel, bp + k * math.sin(theta), bq * cf - br * sf, k)
        obs[12:] = ref18
        return obs

    def _crash_reason(self, obs: list[float]) -> str | None:
        x, y, z, phi, theta = obs[:5]
        if abs(phi) > self.max_tilt or abs(theta) > self.max_tilt:
            return "tilt"
        (x0, x1), (y0, y1), (z0, z1) = self._bounds_l
        if not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1):
            return "out_of_bounds"
        if self._took_off:
            if z < GROUND_CLEARANCE + 0.02:
                return "ground_impact"
        elif z > GROUND_CLEARANCE + 0.1:
            self._took_off = True
        return None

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

    def close(self) -> None:
        if self._client is not None:
            if p.isConnected(physicsClientId=self._client):
                p.disconnect(physicsClientId=self._client)
            self._client = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
