"""``TiltedHexarotor-v0``: a passively tilted, fully actuated hexarotor in PyBullet.

Engine glue only: the math lives in :mod:`hexa_gym.model.allocation`, :mod:`hexa_gym.model.kinematics` and
:mod:`hexa_gym.model.params`, the observation layout in :mod:`hexa_gym.task.observation`, the wrapper
protocol in :mod:`hexa_gym.protocol`, the rotor model in :mod:`hexa_gym.model.motor`; the checked settings in
:mod:`hexa_gym.task.settings`, the action and its rotor commands in :mod:`hexa_gym.task.actions`, the start in
:mod:`hexa_gym.task.initial_state`, the reward in :mod:`hexa_gym.task.reward` and the crash rule in
:mod:`hexa_gym.task.termination`.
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

from hexa_gym.envs.host import ExternalWrenchMixin
from hexa_gym.model.allocation import allocation_matrix, geometry_from_params
from hexa_gym.model.kinematics import (
    body_rates_from_world,
    euler_from_matrix,
    euler_rate_matrix,
    euler_rates_from_body_components,
    matrix_from_quaternion,
    rotate,
)
from hexa_gym.model.motor import held_command_thrusts, motor_decays
from hexa_gym.model.params import DEFAULT_CONTROL_HZ, DEFAULT_PHYSICS_HZ, GROUND_CLEARANCE, HexarotorParams
from hexa_gym.protocol import HEXA_GYM_LAYOUT, State
from hexa_gym.task import initial_state as start
from hexa_gym.task.actions import action_space, check_action, rotor_commands
from hexa_gym.task.info import step_info
from hexa_gym.task.observation import OBS_SIZE, X1, X2
from hexa_gym.task.reward import RewardWeights, tracking_reward
from hexa_gym.task.settings import (
    CLOSED,
    MAX_PHYSICS_HZ,
    EnvSettings,
    available_render_modes,
    display_available,
    episode_steps,
    nominal_params,
)
from hexa_gym.task.termination import TAKE_OFF_HEIGHT, crash_flags, crash_reason
from hexa_gym.task.trajectories import Reference, Trajectory
from hexa_gym.validation import real_array, reference_vector

__all__ = ["GROUND_CLEARANCE", "MAX_PHYSICS_HZ", "URDF_PATH", "TiltedHexarotorEnv", "display_available"]

Array = NDArray[np.float64]

URDF_PATH = str(resources.files("hexa_gym.envs") / "assets" / "tilted_hexarotor.urdf")


class TiltedHexarotorEnv(ExternalWrenchMixin, gym.Env):
    """A passively tilted hexarotor (the paper's airframe) that tracks a reference trajectory.

    Six rotors at ``k * 60 deg``, each tilted by ``(-1)^k * 20 deg`` about its arm (eqs. 31-34), each a
    first-order lag from command to speed with thrust ``k_f w^2`` and drag torque ``sigma`` x thrust; the
    body wrench plus the wrappers' external wrench is applied at every physics sub-step.

    - **Action**: ``action_mode="speeds"``: ``Box(0, omega_max, (6,))`` rotor speeds in rad/s (finite values
      outside are clipped, ``info["n_clipped"]``); ``"wrench"``: a body force (N) and torque (N m), clipped
      to the box and allocated with the *nominal* params. NaN/inf raise ``ValueError``, complex, bool or
      str ``TypeError``.
    - **Observation**: 30 floats (:mod:`hexa_gym.task.observation`): ``x1 = (p, eta)``, ``x2``, then the
      reference pose, velocity and acceleration.
    - **Reward**: :func:`~hexa_gym.task.reward.tracking_reward` with :class:`RewardWeights`.
    - **Episode end**: terminated on a crash (:mod:`hexa_gym.task.termination`), truncated at ``duration``.
    - **Arguments**: ``task``, ``duration`` (s), ``initial_state`` (``"air"``, ``"ground"`` or a dict),
      ``physics_hz`` / ``control_hz`` (default 1000 / 250), ``params`` (the *true* airframe),
      ``action_mode``, ``render_mode``, ``reward_weights``, ``max_tilt_deg``, ``bounds`` (m),
      ``init_noise`` (m, rad). ``reset(options=...)`` takes ``task``, ``duration`` and ``initial_state``.
      Each is checked at construction; a bad value raises ``ValueError`` / ``TypeError`` naming it.
    - **Wrapper protocol**: the members of :mod:`hexa_gym.protocol`.

    The full description (every argument, the observation table, the crash rules, the version history)
    is the [environment page](../../../environment.md#reference) of the documentation.
    """

    metadata = {
        "render_modes": ["human", "rgb_array"],
        "render_fps": DEFAULT_CONTROL_HZ,
    }  # per instance: its control_hz
    observation_layout = HEXA_GYM_LAYOUT  # where x1, x2 are in the observation (for SensorNoise)

    def __init__(
        self,
        task: Trajectory | None = None,
        duration: float = 10.0,
        initial_state: str | dict[str, Any] = "air",
        physics_hz: int = DEFAULT_PHYSICS_HZ,
        control_hz: int = DEFAULT_CONTROL_HZ,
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
        params, self.allocator = nominal_params(params)
        cfg.publish(self)
        # Render modes this machine can open (Gymnasium's check_env opens each listed one), and one frame per
        # control step played at the control rate: RecordVideo on this env gives a video in real time.
        self.metadata = {
            **type(self).metadata,
            "render_modes": available_render_modes(),
            "render_fps": self.control_hz,
        }

        self.params = params  # nominal: what controllers and the wrench mixer are told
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
        # the external wrenches summed, as plain floats: force_world (N), torque_body (N m); None: changed since
        self._ext: tuple[float, ...] | None = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self._time = 0.0
        self._steps = 0
        self._w: list[float] = [0.0] * n  # actual rotor speeds, rad/s
        self._thrust: list[float] = [0.0] * n  # N
        self._omega_max = float(params.omega_max)
        self._no_saturation = np.zeros(n, dtype=bool)
        self._ref_cache: tuple[Reference | None, list[float]] = (None, [0.0] * 18)
        self._obs = np.zeros(OBS_SIZE)
        self._pose: tuple | None = None  # (position, R_b's 9 entries) of the last engine read
        self._truth_raw: tuple = ()  # that read as plain floats, and the State built from it (true_state)
        self._truth: State | None = None

    # ------------------------------------------------------------------ configuration
    def _set_task(self, task: Trajectory | None, duration: float, initial_state: str | dict[str, Any]) -> None:
        """Check and store the task, duration and start (checked now rather than at ``reset()``)."""
        self.task, self.duration = start.check_episode(task, duration, initial_state, self.params, self._bounds_l)
        self.initial_state = initial_state
        self._max_steps = episode_steps(self.duration, self.control_hz)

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
        self._decay_up, self._decay_down = motor_decays(self.physics_dt, params.tau_up, params.tau_down)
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

    def _external_wrench_changed(self) -> None:  # summed when next read (after all the wrappers of a step set theirs)
        self._ext = None

    def _external_sum(self) -> tuple[float, ...]:
        """The external wrenches summed, as plain floats for the step loop, kept in ``_ext`` until they change."""
        self._ext = self.external_wrenches.total_floats
        return self._ext

    @property
    def true_state(self) -> State:
        """The true body state (no sensor noise) since the last step or reset, read-only.

        It holds the numbers of the observation's x1 and x2 (the engine read at the end of that step), with the
        body angular velocity and the rotation matrix; the body does not move between steps, so it is built once
        per step from that read, when first asked for.
        """
        self._require_open()
        if self._truth is None:
            pos, euler, vel, rates, omega_b, r = self._truth_raw
            flat = np.array(pos + euler + vel + rates + omega_b + r)  # one read-only array (of tuples); fields view it
            flat.setflags(write=False)
            self._truth = State(flat[0:3], flat[3:6], flat[6:9], flat[9:12], flat[12:15], flat[15:24].reshape(3, 3))
        return self._truth

    @property
    def true_velocity(self) -> Array:
        """The velocity of :attr:`true_state`, m/s, world frame, (3,), a new array: for a wrapper that needs only it
        (``DrydenWind``), without building the whole state."""
        self._require_open()
        return np.array(self._truth_raw[2])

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
        self._obs = self._observe(ref)[0]
        if not (math.isfinite(sum(self._obs.tolist())) or np.isfinite(self._obs).all()):
            self._needs_reset = True
            raise ValueError(
                f"initial_state {self.initial_state!r} gives a non-finite start in the engine "
                f"(velocity or euler_rates too large): {self._obs[X1.start : X2.stop].tolist()}"
            )
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), self._info(crashed=False, reason=None)

    def step(self, action: ArrayLike) -> tuple[Array, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            self._require_open()
            raise RuntimeError("call reset() before step() (and after an episode ends)")
        cmd_l, n_clipped, saturated = rotor_commands(
            check_action(action, self._n, self.action_mode), self.action_mode, self._omega_max, self._wrench_box,
            self.allocator,
        )  # fmt: skip
        if saturated is None:
            saturated = self._no_saturation
        self._last_cmd, self._n_clipped, self._saturated = cmd_l, n_clipped, saturated

        cid, body = self._client, self._body
        wrench = self._F.dot  # thrusts (N) -> body wrench (N, N m); the same numbers as F @ thrust, a little faster
        ext = self._ext
        if ext is None:  # the wrappers set their wrenches since
            ext = self._external_sum()
        pose = self._pose  # read at the end of the last step (or reset): the body has not moved since
        # the motor model of both engines (hexa_gym.model.motor): the exact first-order lag under the held command,
        # all sub-steps at once (the rotors do not depend on the body)
        thrusts, self._w = held_command_thrusts(
            self._w, cmd_l, self._decay_up, self._decay_down, self._gain, self.substeps
        )
        for thrust in thrusts:
            fx, fy, fz, tx, ty, tz = wrench(thrust).tolist()
            if pose is None:
                pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=cid)
                r = matrix_from_quaternion(quat)
            else:
                (pos, r), pose = pose, None
            gx, gy, gz = rotate(r, fx, fy, fz)
            force = (gx + ext[0], gy + ext[1], gz + ext[2])
            torque = rotate(r, tx + ext[3], ty + ext[4], tz + ext[5])
            p.applyExternalForce(body, -1, force, pos, p.WORLD_FRAME, physicsClientId=cid)
            p.applyExternalTorque(body, -1, torque, p.WORLD_FRAME, physicsClientId=cid)
            p.stepSimulation(physicsClientId=cid)
        self._thrust = thrusts[-1]
        self._steps += 1
        self._time = self._steps * self.control_dt

        ref = self.task.sample(self._time)  # checked in _observe when it changes
        obs, values = self._observe(ref)
        if not math.isfinite(sum(values)):
            reason, obs = "numerical", self._obs.copy()
            values = obs.tolist()
        else:
            x, y, z, phi, theta, _ = values[X1]
            tilt, out, impact, self._took_off = crash_flags(
                x, y, z, phi, theta, self._bounds_l, self.max_tilt, self._took_off
            )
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
    def _observe(self, ref: Reference) -> tuple[Array, list[float]]:
        """Read the engine state: the observation, and the same 30 numbers as plain floats (the hot path)."""
        pos, quat = p.getBasePositionAndOrientation(self._body, physicsClientId=self._client)
        vel, ang = p.getBaseVelocity(self._body, physicsClientId=self._client)
        # the kinematics of both engines (hexa_gym.model.kinematics): Euler angles from R_b (eq. 16), body rates
        # R^T omega_world, then eta_dot = Omega(eta)^-1 omega_body (eq. 18's Omega)
        r = matrix_from_quaternion(quat)
        self._pose = pos, r  # the next step's first sub-step starts from this pose
        phi, theta, psi = euler_from_matrix(r)
        omega_b = body_rates_from_world(r, *ang)
        rates = euler_rates_from_body_components(phi, theta, *omega_b)
        self._truth_raw, self._truth = (pos, (phi, theta, psi), vel, rates, omega_b, r), None  # see true_state
        cached, ref18 = self._ref_cache
        if ref is not cached:
            ref18 = reference_vector(ref, self._time).tolist()
            self._ref_cache = (ref, ref18)
        values = [*pos, phi, theta, psi, *vel, *rates, *ref18]
        return np.array(values), values

    def _info(self, crashed: bool, reason: str | None) -> dict[str, Any]:
        ext = self._ext
        if ext is None:
            ext = self._external_sum()
        return step_info(
            self._time, np.array(ext[:3]), np.array(ext[3:]), np.array(self._w), np.array(self._last_cmd),
            np.array(self._thrust), self._saturated.copy(), self._n_clipped, crashed, reason,
        )  # fmt: skip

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
            raise RuntimeError(CLOSED)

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
