"""Time the default sweep (every scenario x every available policy x each scenario's seeds) on the vector engine.

Usage::

    python experiments/sweep_speed.py                            # the 145 runs, full length; prints seconds + load
    python experiments/sweep_speed.py --time-scale 0.2           # the short versions
    python experiments/sweep_speed.py --reference results/       # also: per-run metric differences vs a PyBullet sweep
    python experiments/sweep_speed.py --out /tmp/vec-sweep       # also: write the entries (summary.json) there

It builds the jobs as ``compare.py`` does and calls :func:`hexa_gym.evaluation.vector_sweep.run_jobs`; nothing is
written unless ``--out`` is given. The PyBullet engine's time for the same sweep is ``compare.py``'s
``timing.json`` (``sweep_wall_s``).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import time
from pathlib import Path

from hexa_gym.evaluation.engines import engine_table, load_reference, run_differences
from hexa_gym.evaluation.registry import check_available, policy_names
from hexa_gym.evaluation.runner import Job
from hexa_gym.evaluation.scenarios import SCENARIO_NAMES, get_scenario
from hexa_gym.evaluation.vector_sweep import run_jobs


def default_jobs(time_scale: float = 1.0, policies: list[str] | None = None) -> list[Job]:
    """The jobs of ``compare.py`` with no arguments: every scenario x every available policy x its seeds."""
    names = [p for p in (policies or policy_names()) if check_available(p) is None]
    return [
        Job(s, p, seed, time_scale, "logs") for s in SCENARIO_NAMES for p in names for seed in get_scenario(s).seeds
    ]


def _load() -> str:
    try:
        a1, a5, a15 = os.getloadavg()
        return f"load average {a1:.2f} {a5:.2f} {a15:.2f}"
    except OSError:
        return "load average unknown"


def _cpu_s() -> float:
    """CPU seconds (user + system) of this process and of its finished child processes."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--time-scale", type=float, default=1.0, help="every time x K (default 1: full length)")
    p.add_argument("--policies", nargs="+", metavar="NAME", help="subset of the registered policies")
    p.add_argument("--reference", type=Path, metavar="DIR", help="a PyBullet sweep (summary.json) to compare with")
    p.add_argument("--workers", type=int, help="processes for the batches (default: run_jobs' own, 2)")
    p.add_argument("--out", type=Path, metavar="DIR", help="write the vector entries to DIR/summary.json")
    args = p.parse_args(argv)
    jobs = default_jobs(args.time_scale, args.policies)
    print(f"[sweep_speed] {len(jobs)} runs on the vector engine; before: {_load()}", file=sys.stderr)
    t0, c0 = time.perf_counter(), _cpu_s()
    outcomes = run_jobs(jobs, workers=args.workers)
    wall = time.perf_counter() - t0
    for child in multiprocessing.active_children():  # the workers exit after their last result: reap them, so that
        child.join()  # their CPU time is counted
    cpu = _cpu_s() - c0
    entries = [entry for entry, _, _ in outcomes]
    errors = [e for e in entries if e.get("error")]
    print(
        f"vector engine: {len(jobs)} runs in {wall:.1f} s wall, {cpu:.1f} s CPU (this process and its workers; "
        f"{_load()}); {len(errors)} error runs"
    )
    for e in errors[:5]:
        print(f"  error: {e['scenario']}/{e['policy']}/{e['seed']}: {e['error']}")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "summary.json").write_text(json.dumps({"runs": entries, "engine": "vector"}, indent=1) + "\n")
    if args.reference is not None:
        reference, meta = load_reference(args.reference)
        ref = {(r["scenario"], r["policy"], int(r["seed"])): r for r in reference}
        print(f"differences vs {meta['path']} (commit {meta.get('commit', 'not recorded')}):")
        for e in entries:
            other = ref.get((e["scenario"], e["policy"], int(e["seed"])))
            if other is None:
                continue
            diffs = {k: v for k, v in run_differences(e, other).items() if v is not None}
            worst = max(diffs, key=lambda k: diffs[k] / (1e-9 + abs(other["metrics"][k] or 0.0)), default=None)
            rms = diffs.get("rms_position_error_m")
            print(f"  {e['scenario']:24s} {e['policy']:17s} {e['seed']}  |d rms| {rms:.2e} m"
                  + (f"  worst relative: {worst} {diffs[worst]:.3g}" if worst else ""))  # fmt: skip
        for row in engine_table(entries, args.reference):
            print(f"  {row['scenario']:24s} runs {row['runs']:2d}  max|d rms| {row['max_rms_diff_m']:.2e} m  "
                  f"max|d other| {row['max_other_diff']:.2e} ({row['other_metric']})  crashes agree "
                  f"{row['crash_agree']}/{row['runs']}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
