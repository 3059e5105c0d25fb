"""Side-by-side speed of this tree against other versions of hexa_gym: ``env.step`` and single ``predict``.

Usage::

    python experiments/speed_vs_ref.py --ref stop7=33775e3 --ref main=main
    python experiments/speed_vs_ref.py --ref old=/path/to/a/checkout --rounds 7

Each ``--ref LABEL=WHERE`` names a source tree: a directory holding a ``hexa_gym`` package, or a git commit of
this repository (exported with ``git archive`` into a temporary directory). The tree this script lives in is
always measured too, as ``this``. Every round runs one subprocess per tree, in alternating order, with
``PYTHONPATH`` pointing at that tree, so that the load of a shared machine falls on all versions alike. A
round's figure is its fastest timed chunk, in the process's CPU time by default (the time a busy machine makes
it wait is left out); the script prints, per figure, the median and the fastest over rounds, in microseconds
per call, with the ratio to the first ``--ref``, then one JSON line with every sample.

Figures (public API only, so that old versions run them too):

* ``step_240``: ``TiltedHexarotorEnv(physics_hz=240, control_hz=240).step`` at hover speeds;
* ``step_1000_250``: the same at the default 1000 / 250 Hz (4 physics sub-steps);
* ``pd``, ``adrc``, ``smc``: ``predict`` of one observation (the hover observation at 1 m, unsaturated), with
  ``episode_start=False``, for :class:`~hexa_gym.controllers.PDPolicy`, ``ADRCPolicy`` and ``SMCPolicy``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FIGURES = ("step_240", "step_1000_250", "pd", "adrc", "smc")

_WORKER = r"""
import json, sys, time
import numpy as np
from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv

steps, repeats = int(sys.argv[1]), int(sys.argv[2])
clock = time.process_time if sys.argv[3] == "cpu" else time.perf_counter

def best_chunk(fn, n):
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn(n)
        times.append(clock() - t0)
    return min(times) / n * 1e6  # the least-disturbed chunk of this process

def env_step(physics_hz, control_hz, n):
    env = TiltedHexarotorEnv(physics_hz=physics_hz, control_hz=control_hz, duration=1e6)
    action = np.full(6, env.params.hover_speed, dtype=np.float32)
    env.reset(seed=0)
    def run(k):
        for _ in range(k):
            env.step(action)
    run(200)  # warm up
    us = best_chunk(run, n)
    env.close()
    return us

def predict(cls, n):
    policy = cls()
    obs = np.zeros(30)
    obs[2] = obs[14] = 1.0  # hovering at the reference, 1 m up
    policy.predict(obs, episode_start=True)
    def run(k):
        for _ in range(k):
            policy.predict(obs, episode_start=False)
    run(200)
    return best_chunk(run, n)

out = {
    "step_240": env_step(240, 240, steps),
    "step_1000_250": env_step(1000, 250, steps // 4),
    "pd": predict(PDPolicy, steps),
    "adrc": predict(ADRCPolicy, steps),
    "smc": predict(SMCPolicy, steps),
}
print(json.dumps(out))
"""


def _tree(label: str, where: str, tmp: Path, repo: Path) -> Path:
    path = Path(where)
    if (path / "hexa_gym").is_dir():
        return path.resolve()
    dest = tmp / label
    dest.mkdir()
    archive = subprocess.run(["git", "-C", str(repo), "archive", where], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return dest


def _measure(tree: Path, steps: int, repeats: int, clock: str) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run(
        [sys.executable, "-c", _WORKER, str(steps), str(repeats), clock],
        env=env,
        cwd=tree,
        capture_output=True,
        text=True,
    )
    if done.returncode:
        raise SystemExit(f"the worker failed in {tree}:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ref", action="append", default=[], metavar="LABEL=WHERE", help="a tree or commit")
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds (default 5)")
    parser.add_argument("--steps", type=int, default=4000, help="calls per timed chunk (default 4000)")
    parser.add_argument("--repeats", type=int, default=5, help="timed chunks per figure and round (default 5)")
    parser.add_argument(
        "--clock",
        choices=("cpu", "wall"),
        default="cpu",
        help="cpu: the process's CPU time (default; a busy shared machine's waiting is left out), wall: wall time",
    )
    args = parser.parse_args()

    repo = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        trees = {}
        for item in args.ref:
            label, sep, where = item.partition("=")
            if not sep or not label or not where:
                raise SystemExit(f"--ref must be LABEL=WHERE (a directory or a git commit), got {item!r}")
            trees[label] = _tree(label, where, Path(tmp), repo)
        trees["this"] = repo
        samples: dict[str, dict[str, list[float]]] = {label: {f: [] for f in FIGURES} for label in trees}
        labels = list(trees)
        t0 = time.perf_counter()
        for r in range(args.rounds):
            order = labels if r % 2 == 0 else labels[::-1]
            for label in order:
                for f, v in _measure(trees[label], args.steps, args.repeats, args.clock).items():
                    samples[label][f].append(v)
            print(f"round {r + 1}/{args.rounds} done ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)

    medians = {label: {f: statistics.median(v) for f, v in s.items()} for label, s in samples.items()}
    fastest = {label: {f: min(v) for f, v in s.items()} for label, s in samples.items()}
    base = labels[0]
    for name, table in (("median", medians), ("fastest round", fastest)):
        print(f"{name}: us per call ({args.clock} time) over {args.rounds} alternating rounds (ratio to {base})")
        print(f"{'figure':<16}" + "".join(f"{label:>22}" for label in labels))
        for f in FIGURES:
            cells = [f"{table[label][f]:8.2f} ({table[label][f] / table[base][f]:5.3f})" for label in labels]
            print(f"{f:<16}" + "".join(f"{c:>22}" for c in cells))
    print(json.dumps({"medians_us": medians, "samples_us": samples}))


if __name__ == "__main__":
    main()
