"""Does each fast path of model/ and controllers/ earn its place? Times the step it sits in with and without it.

For every fast path, the step it sits in (a policy's ``predict`` on one observation, or one PyBullet env step at the
default rates) is timed with the code as it is and with the path removed (the general code alone, patched in for the
measurement), alternating the two in rounds in one process so that the machine's load hits both alike. It prints
each step's median time per call for both and the share of the step the path saves. The house rule: a path stays
only where it saves more than 5 % of its step.

    python experiments/fastpath_check.py            # all paths, 7 rounds
    python experiments/fastpath_check.py --rounds 3 --calls 500

The removed versions are written here, next to the measurement, not in the package.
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
from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy, base, observers, policy_io
from hexa_gym.model import allocation, kinematics, motor
from hexa_gym.model.allocation import Allocator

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


def wrap_angle_no_shortcut(angle):  # wrap_angle without the ``type(angle) is float`` shortcut
    if isinstance(angle, (float, int)) and not isinstance(angle, bool):
        if -math.pi < angle <= math.pi:
            return float(angle)
        return math.pi - (math.pi - float(angle)) % (2.0 * math.pi)
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def wrap_angle_numpy_only(angle):  # wrap_angle with no float path at all (numbers go through numpy too)
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def ops_no_shortcut(x):  # kinematics.ops without the ``type(x) is float`` shortcut
    return kinematics._ScalarOps if isinstance(x, (float, int)) else kinematics._ArrayOps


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
    return [(kinematics, "wrap_angle", fn), (base._Ops, "wrap", staticmethod(fn)), (observers, "wrap_angle", fn)]


PATHS: dict[str, tuple[str, list[tuple[object, str, object]]]] = {
    "allocation.feasible_thrusts plain-float path": (
        "policies",
        [(allocation.Allocator, "feasible_thrusts", feasible_thrusts_general)],
    ),
    "kinematics.wrap_angle: type(angle) is float shortcut": ("policies", _wrap_targets(wrap_angle_no_shortcut)),
    "kinematics.wrap_angle: float path (numpy only)": ("policies", _wrap_targets(wrap_angle_numpy_only)),
    "kinematics.ops: type(x) is float shortcut": ("env+policies", [(kinematics, "ops", ops_no_shortcut)]),
    "policy_io sum-of-squares accept": ("policies", [(policy_io, "check_observation_values", check_values_max_only)]),
    "motor.held_command_thrusts plain-float loop": ("env", []),  # patched in the env module below
}

# ----------------------------------------------------------------------------------- the steps


def _observations(n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    obs = rng.normal(scale=0.05, size=(n, 30))
    obs[:, 2] += 1.0
    obs[:, 14] += 1.0
    return list(obs)


def policy_step(cls: type) -> Callable[[int], float]:
    policy = cls()
    obs = _observations(64)

    def run(calls: int) -> float:
        policy.reset()
        t0 = time.perf_counter()
        for k in range(calls):
            policy.predict(obs[k % 64])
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
        out |= {f"{c.__name__}.predict": policy_step(c) for c in (PDPolicy, SMCPolicy, ADRCPolicy)}
    return out


def measure(name: str, rounds: int, calls: int) -> None:
    kind, targets = PATHS[name]
    if name.startswith("motor."):
        from hexa_gym.envs import tilted_hexarotor

        targets = [(tilted_hexarotor, "held_command_thrusts", held_command_thrusts_general)]
    print(f"\n{name}")
    for step, run in steps_for(kind).items():
        run(calls // 5)  # warm up
        with_path, without = [], []
        for _ in range(rounds):
            with_path.append(run(calls))
            with patched(targets):
                without.append(run(calls))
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
