"""Does each fast path of model/ and controllers/ earn its place? Times the step it sits in with and without it.

For every fast path, the step it sits in (a policy's ``predict`` on one observation of its own flight, or one PyBullet
env step at the default rates) is timed with and without the path, alternating the two in rounds in one process so
that the machine's load hits both alike. A path that was kept is removed for the measurement (the general code alone,
patched in); a path that was deleted is put back. It prints each step's median time per call for both and the share
of the step the path saves. The house rule: a path stays only where it saves more than 5 % of its step.

    python experiments/fastpath_check.py            # all paths, 7 rounds
    python experiments/fastpath_check.py --rounds 3 --calls 500

The patched-in versions are written here, next to the measurement, not in the package.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import statistics
import time
from collections.abc import Callable, Iterator

import gymnasium as gym
import numpy as np

import hexa_gym  # noqa: F401  (registers the env id)
from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy, base, law_ops, observers, policy_io
from hexa_gym.model import allocation, dynamics, kinematics, motor
from hexa_gym.model.allocation import Allocator
from hexa_gym.task.trajectories import SetPoint

# ----------------------------------------------------------------------------------- the paths removed


def feasible_thrusts_general(self: Allocator, wrench):  # Allocator.feasible_thrusts without the plain-float path
    u = np.asarray(wrench, dtype=float)
    T = self.max_thrust
    if u.ndim == 1:
        with np.errstate(over="ignore", invalid="ignore"):
            raw = self.pinv.dot(u)
        if raw.min() >= 0.0 and raw.max() <= T:
            return raw
        u, raw = self._bounded(u, raw)
        return self._qp.solve(self._c(raw, u), raw if self.n_rotors == 6 else None)
    raise AssertionError("one wrench only in this check")


def wrap_angle_numpy_only(angle):  # wrap_angle with no float path at all (numbers go through numpy too)
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


# the shortcuts that were deleted (they bought less than 5 % of their step), put back for the measurement


def wrap_angle_with_shortcut(angle):  # wrap_angle with the ``type(angle) is float`` test first
    if type(angle) is float or (isinstance(angle, (float, int)) and not isinstance(angle, bool)):
        if -math.pi < angle <= math.pi:
            return float(angle)
        return math.pi - (math.pi - float(angle)) % (2.0 * math.pi)
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def ops_with_shortcut(x):  # kinematics.ops with the ``type(x) is float`` test first
    return kinematics._ScalarOps if type(x) is float or isinstance(x, (float, int)) else kinematics._ArrayOps


def euler_sincos_with_shortcut(phi, theta, psi):  # kinematics.euler_sincos with math directly for a float
    if type(phi) is float:
        return math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.sin(psi), math.cos(psi)
    m = kinematics.ops(phi)
    return m.sin(phi), m.cos(phi), m.sin(theta), m.cos(theta), m.sin(psi), m.cos(psi)


def omega_solve_with_shortcut(sc, x, y, z):  # kinematics.omega_solve with a float test before the floor
    sf, cf, st, ct, _, _ = sc
    if not (type(ct) is float and abs(ct) > kinematics.COS_THETA_FLOOR):
        ct = kinematics.ops(ct).floor_abs(ct, kinematics.COS_THETA_FLOOR)
    k = (y * sf + z * cf) / ct
    return x + k * st, y * cf - z * sf, k


def held_command_thrusts_general(speed, command, decay_up, decay_down, gain, steps):  # without the list loop
    speed, command, gain = (np.asarray(v, dtype=float) for v in (speed, command, gain))
    decay = motor.lag_decay(speed, command, decay_up, decay_down)
    thrusts = []
    for _ in range(steps):
        speed = motor.first_order_lag(speed, command, decay)
        thrusts.append(motor.rotor_thrust(gain, speed))
    return thrusts, speed


_check_values = policy_io.check_observation_values


def check_values_max_only(batch, limit=policy_io.OBS_LIMIT):  # without the sum-of-squares accept
    if not batch.size or float(np.abs(batch).max()) <= limit:
        return
    _check_values(batch, limit)  # the error messages


def check_values_min_max(batch, limit=policy_io.OBS_LIMIT):  # one path for all sizes: min and max, no allocation
    if not batch.size or (batch.max() <= limit and batch.min() >= -limit):  # NaN fails both
        return
    _check_values(batch, limit)


@contextlib.contextmanager
def patched(targets: list[tuple[object, str, object]]) -> Iterator[None]:
    saved = [(obj, name, obj.__dict__[name]) for obj, name, _ in targets]
    try:
        for obj, name, value in targets:
            setattr(obj, name, value)
        yield
    finally:
        for obj, name, value in saved:
            setattr(obj, name, value)


def _wrap_targets(fn: Callable) -> list[tuple[object, str, object]]:
    return [(kinematics, "wrap_angle", fn), (law_ops._Ops, "wrap", staticmethod(fn)), (observers, "wrap_angle", fn)]


PATHS: dict[str, tuple[str, str, list[tuple[object, str, object]]]] = {
    # name: (the steps it sits in, "kept" (patched: the path removed) or "deleted" (patched: the path put back),
    #        the patches)
    "allocation.feasible_thrusts plain-float path": (
        "policies",
        "kept",
        [(allocation.Allocator, "feasible_thrusts", feasible_thrusts_general)],
    ),
    "kinematics.wrap_angle float path": ("policies", "kept", _wrap_targets(wrap_angle_numpy_only)),
    "policy_io sum-of-squares accept": (
        "policies",
        "kept",
        [(policy_io, "check_observation_values", check_values_max_only)],
    ),
    "policy_io: a min/max test in place of both accepts": (
        "policies",
        "kept",
        [(policy_io, "check_observation_values", check_values_min_max)],
    ),
    "motor.held_command_thrusts plain-float loop": ("env", "kept", []),  # patched in the env module below
    "kinematics.wrap_angle: type(angle) is float first": (
        "policies",
        "deleted",
        _wrap_targets(wrap_angle_with_shortcut),
    ),
    "kinematics.ops: type(x) is float first": ("env+policies", "deleted", [(kinematics, "ops", ops_with_shortcut)]),
    "kinematics.euler_sincos: math directly for a float": (
        "env+policies",
        "deleted",
        [(m, "euler_sincos", euler_sincos_with_shortcut) for m in (kinematics, base, dynamics)],
    ),
    "kinematics.omega_solve: float test before the floor": (
        "env+policies",
        "deleted",
        [(m, "omega_solve", omega_solve_with_shortcut) for m in (kinematics, dynamics)],
    ),
}

# ----------------------------------------------------------------------------------- the steps


def flight_observations(cls: type, n: int) -> list[np.ndarray]:
    """``n`` observations of ``cls`` flying itself (a 2 s move of (0.5, -0.3, 0.3) m and 0.3 rad of yaw, then
    hover): the states that policy meets (random observations would mostly time the saturated, QP path instead)."""
    task = SetPoint(pose=(0.5, -0.3, 1.3, 0.0, 0.0, 0.3), start=(0.0, 0.0, 1.0, 0.0, 0.0, 0.0), duration=2.0)
    env = gym.make("TiltedHexarotor-v0", task=task, disable_env_checker=True)
    policy = cls.from_env(env)
    obs, _ = env.reset(seed=0)
    out = []
    for _ in range(n):
        out.append(np.asarray(obs, dtype=float))
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            obs, _ = env.reset(seed=len(out))
    env.close()
    return out


def policy_step(cls: type, obs: list[np.ndarray]) -> Callable[[int], float]:
    policy = cls()
    saturated = 0
    for o in obs:
        policy.predict(o)
        saturated += policy.saturated
    print(f"  ({cls.__name__}: the rotors saturate at {saturated} of the {len(obs)} observations of its flight)")

    def run(calls: int) -> float:
        policy.reset()
        t0 = time.perf_counter()
        for k in range(calls):
            policy.predict(obs[k % len(obs)])
        return (time.perf_counter() - t0) / calls

    return run


def env_step() -> Callable[[int], float]:
    env = gym.make("TiltedHexarotor-v0", disable_env_checker=True)
    env.reset(seed=0)
    hover = np.full(6, float(env.unwrapped.params.hover_speed), dtype=np.float32)

    def run(calls: int) -> float:
        env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(calls):
            env.step(hover)
        return (time.perf_counter() - t0) / calls

    return run


def steps_for(kind: str) -> dict[str, Callable[[int], float]]:
    out: dict[str, Callable[[int], float]] = {}
    if "env" in kind:
        out["env.step"] = env_step()
    if "polic" in kind:
        out |= {
            f"{c.__name__}.predict": policy_step(c, flight_observations(c, 1000))
            for c in (PDPolicy, SMCPolicy, ADRCPolicy)
        }
    return out


def measure(name: str, rounds: int, calls: int) -> None:
    kind, status, targets = PATHS[name]
    if name.startswith("motor."):
        from hexa_gym.envs import tilted_hexarotor

        targets = [(tilted_hexarotor, "held_command_thrusts", held_command_thrusts_general)]
    print(f"\n{name} ({status})")
    for step, run in steps_for(kind).items():
        run(calls // 5)  # warm up
        current, patched_in = [], []
        for _ in range(rounds):
            current.append(run(calls))
            with patched(targets):
                patched_in.append(run(calls))
        with_path, without = (current, patched_in) if status == "kept" else (patched_in, current)
        a, b = statistics.median(with_path), statistics.median(without)
        print(f"  {step:<22} with {a * 1e6:8.2f} us   without {b * 1e6:8.2f} us   saves {100 * (b - a) / b:6.1f} %")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=7, help="alternating rounds per step (default 7)")
    p.add_argument("--calls", type=int, default=2000, help="calls per round (default 2000)")
    p.add_argument("--only", nargs="+", metavar="TEXT", help="only the paths whose name contains one of these")
    args = p.parse_args(argv)
    if args.rounds < 1 or args.calls < 10:
        p.error(f"--rounds must be >= 1 and --calls >= 10, got {args.rounds} and {args.calls}")
    names = [n for n in PATHS if not args.only or any(t in n for t in args.only)]
    for name in names:
        measure(name, args.rounds, args.calls)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
