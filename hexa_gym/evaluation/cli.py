"""Command line of the comparison (``python experiments/compare.py``): parse, check, sweep, write.

::

    python experiments/compare.py                                  # every scenario x policy
    python experiments/compare.py --scenarios paper_wind_shear paper_smc_comparison --policies adrc smc
    python experiments/compare.py --quick --out /tmp/quick         # shortened durations (tests)

Names are checked, and ``--out`` is created and test-written, before any simulation starts.
Outputs under ``--out`` (default ``results/``): ``summary.json``, ``metrics.csv``, ``report.md``,
``README_table.md``, ``timing.json``, ``figures/*.png`` and ``logs/*.npz``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from hexa_gym.evaluation.policies import POLICIES, POLICY_NAMES, check_available
from hexa_gym.evaluation.report import (
    README_END,
    README_START,
    update_readme,
    write_csv,
    write_readme_table,
    write_report,
    write_summary,
)
from hexa_gym.evaluation.runner import Job, run_sweep, versions
from hexa_gym.evaluation.scenarios import SCENARIO_NAMES, get_scenario


def check_names(kind: str, given: list[str] | None, valid: tuple[str, ...]) -> list[str]:
    """``given`` (``None``: all of ``valid``), in ``valid``'s order; ``ValueError`` lists the valid names."""
    if not given:
        return list(valid)
    names = [n for g in given for n in g.split(",") if n]
    unknown = [n for n in names if n not in valid]
    if unknown:
        plural = {"scenario": "scenarios", "policy": "policies"}.get(kind, kind + "s")
        raise ValueError(f"unknown {kind} {', '.join(map(repr, unknown))}; valid {plural}: {', '.join(valid)}")
    return [v for v in valid if v in names]


def check_out_dir(out: Path) -> Path:
    """Create ``out`` and prove it is writable; ``OSError`` subclasses become ``ValueError``."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write_test"
        probe.write_text("ok")
        probe.unlink()
        (out / "logs").mkdir(exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--out {str(out)!r} is not writable: {exc}") from exc
    return out


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="compare.py",
        description="Re-run the paper's case studies and the harder cases; compare ADRC, SMC, PD and the RL residual.",
    )
    p.add_argument("--scenarios", nargs="+", metavar="NAME", help=f"subset of: {', '.join(SCENARIO_NAMES)}")
    p.add_argument("--policies", nargs="+", metavar="NAME", help=f"subset of: {', '.join(POLICY_NAMES)}")
    p.add_argument(
        "--seeds", nargs="+", type=int, metavar="K", help="seeds for every scenario (default: each scenario's own)"
    )
    p.add_argument("--workers", type=int, default=2, help="processes (default 2; 1 runs in this process)")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results/)")
    p.add_argument("--quick", action="store_true", help="shortened durations (for tests; not the paper's timings)")
    p.add_argument("--no-progress", action="store_true", help="no tqdm bar")
    p.add_argument(
        "--readme",
        type=Path,
        metavar="FILE",
        help="also put the results table into FILE's marked results block (e.g. README.md)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the comparison; returns the exit status (argument errors exit with status 2)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        scenarios = check_names("scenario", args.scenarios, SCENARIO_NAMES)
        policies = check_names("policy", args.policies, POLICY_NAMES)
        if args.workers < 1:
            raise ValueError(f"--workers must be >= 1, got {args.workers}")
        out = check_out_dir(args.out)
        if args.readme is not None:
            text = args.readme.read_text() if args.readme.is_file() else ""
            if README_START not in text or README_END not in text:
                raise ValueError(f"--readme {args.readme} has no results block ({README_START} ... {README_END})")
    except ValueError as exc:
        parser.error(str(exc))
    skipped = []
    for name in list(policies):
        reason = check_available(name)
        if reason:
            print(f"[compare] {reason}", file=sys.stderr)
            skipped.append(reason)
            policies.remove(name)
    jobs = [
        Job(s, p, seed, args.quick, str(out / "logs"))
        for s in scenarios
        for p in policies
        for seed in (args.seeds or get_scenario(s, args.quick).seeds)
    ]
    print(f"[compare] {len(jobs)} runs: {len(scenarios)} scenarios x {len(policies)} policies, "
          f"{args.workers} worker(s) -> {out}", file=sys.stderr)  # fmt: skip
    t0 = time.perf_counter()
    runs, walls = run_sweep(jobs, workers=args.workers, progress=not args.no_progress)
    sweep_s = time.perf_counter() - t0
    for r in runs:
        if r["metrics"]["crashed"]:
            m = r["metrics"]
            print(f"[compare] {r['scenario']} / {r['policy']} / seed {r['seed']}: crashed at "
                  f"{m['crash_time_s']:.3f} s ({m['crash_reason']}){' - ' + r['error'] if r.get('error') else ''}",
                  file=sys.stderr)  # fmt: skip
    write_outputs(out, runs, scenarios, policies, skipped, args, sweep_s, walls, t0)
    return 0


def write_outputs(
    out: Path,
    runs: list[dict[str, Any]],
    scenarios: list[str],
    policies: list[str],
    skipped: list[str],
    args: argparse.Namespace,
    sweep_s: float,
    walls: dict[str, float],
    t0: float,
) -> None:
    """Write every output file and print where they are."""
    from hexa_gym.evaluation.plots import make_figures

    paths = [write_summary(out, runs, versions(), args.quick), write_csv(out, runs)]
    figures = make_figures(out, runs, scenarios, policies)
    cmd = "python experiments/compare.py" + (" " + shlex.join(sys.argv[1:]) if sys.argv[1:] else "")
    meta = {
        "command": cmd,
        "quick": args.quick,
        "wall_s": time.perf_counter() - t0,
        "skipped": skipped,
        "descriptions": {p: POLICIES[p].description for p in policies},
    }
    paths.append(write_report(out, runs, scenarios, policies, figures, meta))
    paths.append(write_readme_table(out, runs, scenarios, policies, figures))
    if getattr(args, "readme", None) is not None:
        paths.append(update_readme(args.readme, paths[-1]))
    timing = {"sweep_wall_s": round(sweep_s, 2), "total_wall_s": round(time.perf_counter() - t0, 2),
              "workers": args.workers, "runs_wall_s": {k: round(v, 2) for k, v in sorted(walls.items())}}  # fmt: skip
    (out / "timing.json").write_text(json.dumps(timing, indent=1) + "\n")
    for pth in [*paths, *figures]:
        print(f"[compare] wrote {pth}", file=sys.stderr)
    print(f"[compare] done in {timing['total_wall_s']:.1f} s (sweep {sweep_s:.1f} s)", file=sys.stderr)
