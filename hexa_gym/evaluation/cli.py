"""Command line of the comparison (``python experiments/compare.py``): parse, check, sweep, write.

::

    python experiments/compare.py                                  # every scenario x policy
    python experiments/compare.py --scenarios paper_wind_shear paper_smc_comparison --policies adrc smc
    python experiments/compare.py --quick                          # every time x 0.2 (tests), into runs/quick/
    python experiments/compare.py --backend ray --address 127.0.0.1:6379   # one Ray task per run, on a cluster

``--quick`` is ``--time-scale 0.2``: every time of every scenario multiplied by 0.2
(:meth:`Scenario.scaled <hexa_gym.evaluation.scenario.Scenario.scaled>`), for tests, not the paper's timings.
Names, seeds, the time scale and ``--out`` are checked before any simulation starts.
Outputs under ``--out`` (default ``results/``; ``runs/quick/`` with a time scale below 1): ``summary.json``,
``metrics.csv``, ``report.md``, ``README_table.md``, ``timing.json``, ``figures/*.png``, ``logs/*.npz``
and, written last, ``COMPLETE``.

Outputs are written into a hidden folder beside ``--out`` (``.OUT.partial-PID``) and renamed into place
only once all are written, so ``--out`` always holds one whole sweep: an interrupted run leaves the
previous output as it was. Ctrl-C (SIGINT, to the process or its group) and SIGTERM stop a sweep within
seconds: the pending runs are cancelled, the workers terminated, the staging folder removed; the exit
status is 130 for SIGINT and 143 for SIGTERM. Workers also end when the sweep's process dies (SIGKILL
included), and the next sweep removes the staging folders that dead processes left (one line says so). A rerun replaces a previous output whole (no stale logs or figures; folders that other scripts
wrote there, such as ``sensing/`` and ``robustness/``, are kept); an existing ``--out`` that is neither
empty nor a compare.py output (no ``summary.json``) is refused.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import signal
import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from hexa_gym.evaluation.registry import POLICIES, check_available, policy_names
from hexa_gym.evaluation.report import (
    README_END,
    README_START,
    update_readme,
    write_csv,
    write_readme_table,
    write_report,
    write_summary,
)
from hexa_gym.evaluation.runner import BACKENDS, Job, run_sweep, versions
from hexa_gym.evaluation.scenario import MIN_TIME_SCALE, QUICK_TIME_SCALE, check_time_scale
from hexa_gym.evaluation.scenarios import SCENARIO_NAMES, get_scenario
from hexa_gym.evaluation.workers import SIGINT_EXIT, SIGTERM_EXIT, Terminated, pid_alive, terminate_on_sigterm

QUICK_OUT = Path("runs/quick")
"""Where a shortened sweep (``--quick``, ``--time-scale`` below 1) writes without ``--out`` (``results/``
holds the full sweep only)."""

COMPLETE = "COMPLETE"
"""Written last into a finished output folder (the command and the UTC time it finished)."""


def check_names(kind: str, given: list[str] | None, valid: tuple[str, ...]) -> list[str]:
    """``given`` (``None``: all of ``valid``), in ``valid``'s order; ``ValueError`` lists the valid names."""
    plural = {"scenario": "scenarios", "policy": "policies"}.get(kind, kind + "s")
    if given is None:
        return list(valid)
    names = [n.strip() for g in given for n in g.split(",") if n.strip()]
    if not names:
        raise ValueError(f"--{plural} got no names ({given!r}); valid {plural}: {', '.join(valid)}")
    unknown = [n for n in names if n not in valid]
    if unknown:
        raise ValueError(f"unknown {kind} {', '.join(map(repr, unknown))}; valid {plural}: {', '.join(valid)}")
    return [v for v in valid if v in names]


def check_seeds(seeds: list[int] | None) -> list[int] | None:
    """``seeds`` if each is an integer >= 0 and none repeats (a repeat would overwrite its own log)."""
    if seeds is None:
        return None
    bad = [s for s in seeds if s < 0]
    if bad:
        raise ValueError(f"--seeds must be integers >= 0, got {', '.join(map(str, bad))}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds must not repeat, got {' '.join(map(str, seeds))}")
    return seeds


def check_out_dir(out: Path) -> Path:
    """Check that ``out`` may be (re)written and create the staging folder beside it; returns the staging folder.

    ``out`` must not exist, be empty, or hold a previous compare.py output (``summary.json``), which
    the finished sweep replaces. Anything else, or a parent that is not writable, is a ``ValueError``.
    """
    out = Path(out).absolute()
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} is not writable: it exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / "summary.json").is_file():
        raise ValueError(
            f"--out {str(out)!r} is not empty and holds no compare.py output (no summary.json); a sweep replaces "
            "its --out whole, so choose a new or empty folder"
        )
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_staging(out)
        staging = out.parent / f".{out.name}.partial-{os.getpid()}"
        shutil.rmtree(staging, ignore_errors=True)
        (staging / "logs").mkdir(parents=True)
    except OSError as exc:
        raise ValueError(f"--out {str(out)!r} is not writable: {exc}") from exc
    return staging


def remove_stale_staging(out: Path) -> list[Path]:
    """Delete the staging folders (``.OUT.partial-PID``, ``.OUT.old-PID``) of sweeps whose process is gone.

    A sweep killed with SIGKILL cannot clean up; the next one does, checking that no process has
    that PID (:func:`~hexa_gym.evaluation.workers.pid_alive`), and says so in one line.
    """
    out = Path(out).absolute()
    stale = []
    for kind in ("partial", "old"):
        for path in out.parent.glob(f".{out.name}.{kind}-*"):
            pid = path.name.rsplit("-", 1)[-1]
            if pid.isdigit() and int(pid) != os.getpid() and not pid_alive(int(pid)) and path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
                stale.append(path)
    if stale:
        print(f"[compare] removed {len(stale)} stale staging folder(s) of dead processes: "
              f"{', '.join(p.name for p in stale)}", file=sys.stderr)  # fmt: skip
    return stale


def publish(staging: Path, out: Path) -> None:
    """Replace ``out`` by the finished ``staging`` folder (two renames; the old output is then deleted).

    Only what a sweep writes is replaced: entries of the old ``out`` that the sweep did not write (the
    folders of other scripts, such as ``results/sensing/`` and ``results/robustness/``) are carried over.
    """
    out = Path(out).absolute()
    old = out.parent / f".{out.name}.old-{os.getpid()}"
    if out.exists():
        out.rename(old)
    staging.rename(out)
    if old.exists():
        for entry in old.iterdir():
            if not (out / entry.name).exists():
                entry.rename(out / entry.name)
        shutil.rmtree(old, ignore_errors=True)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="compare.py",
        description="Re-run the paper's case studies and the harder cases; compare ADRC, SMC, PD and the RL residual.",
    )
    p.add_argument("--scenarios", nargs="+", metavar="NAME", help=f"subset of: {', '.join(SCENARIO_NAMES)}")
    p.add_argument("--policies", nargs="+", metavar="NAME", help=f"subset of: {', '.join(policy_names())}")
    p.add_argument(
        "--seeds", nargs="+", type=int, metavar="K", help="seeds for every scenario (default: each scenario's own)"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=2,
        help="processes, or CPUs of a local Ray (default 2; 1 runs in this process; ignored with --address)",
    )
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        help="local processes (default) or Ray, one task per run (needs the ray extra)",
    )
    p.add_argument(
        "--address",
        metavar="HOST:PORT",
        help="join the Ray cluster there (what `ray start --head` prints; 'auto': the local one); implies --backend ray",
    )
    p.add_argument(
        "--out",
        type=Path,
        help=f"output folder, replaced whole at the end (default results/; {QUICK_OUT}/ with a time scale below 1)",
    )
    short = p.add_mutually_exclusive_group()
    short.add_argument(
        "--time-scale",
        type=float,
        metavar="K",
        help=f"multiply every time of every scenario by K in [{MIN_TIME_SCALE:g}, 1] (default 1: the paper's timings)",
    )
    short.add_argument(
        "--quick",
        action="store_true",
        help=f"the short test versions: --time-scale {QUICK_TIME_SCALE:g} (not the paper's timings)",
    )
    p.add_argument("--no-progress", action="store_true", help="no tqdm bar")
    p.add_argument(
        "--readme",
        type=Path,
        metavar="FILE",
        help="also put the results table into FILE's marked results block (e.g. README.md)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the comparison; returns the exit status (argument errors exit with status 2, a lost cluster 1,
    Ctrl-C 130, SIGTERM 143)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.address and args.backend == "processes":
        parser.error("--address joins a Ray cluster: it needs --backend ray (or no --backend)")
    args.backend = "ray" if args.address else (args.backend or "processes")
    try:
        scenarios = check_names("scenario", args.scenarios, SCENARIO_NAMES)
        policies = check_names("policy", args.policies, policy_names())
        args.seeds = check_seeds(args.seeds)
        args.time_scale = QUICK_TIME_SCALE if args.quick else 1.0 if args.time_scale is None else args.time_scale
        try:
            args.time_scale = check_time_scale(args.time_scale)
        except (TypeError, ValueError):
            raise ValueError(
                f"--time-scale must be a number in [{MIN_TIME_SCALE:g}, 1] (1: the paper's timings; below "
                f"{MIN_TIME_SCALE:g} the runs are too short to measure), got {args.time_scale!r}"
            ) from None
        if args.workers < 1:
            raise ValueError(f"--workers must be >= 1, got {args.workers}")
        if args.backend == "ray":
            from hexa_gym.evaluation.ray_backend import require_ray, split_address

            require_ray()
            if args.address:
                split_address(args.address)
        if args.out is None:
            shortened = args.time_scale != 1.0
            args.out = QUICK_OUT if shortened else Path("results")
            if shortened:
                print(f"[compare] time scale {args.time_scale:g} without --out: writing to {QUICK_OUT}/ "
                      "(results/ is for full runs)", file=sys.stderr)  # fmt: skip
        if args.readme is not None:
            text = args.readme.read_text() if args.readme.is_file() else ""
            if README_START not in text or README_END not in text:
                raise ValueError(f"--readme {args.readme} has no results block ({README_START} ... {README_END})")
    except (ValueError, RuntimeError) as exc:
        parser.error(str(exc))
    skipped = []
    for name in list(policies):
        reason = check_available(name)
        if reason:
            print(f"[compare] {reason}", file=sys.stderr)
            skipped.append(reason)
            policies.remove(name)
    if not policies:
        parser.error("no policy left to run: " + "; ".join(skipped))
    try:
        staging = check_out_dir(args.out)
    except ValueError as exc:
        parser.error(str(exc))
    try:
        with terminate_on_sigterm():
            return _sweep_and_write(args, scenarios, policies, skipped, staging)
    except (KeyboardInterrupt, Terminated) as exc:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not cut the clean-up short
        code = SIGTERM_EXIT if isinstance(exc, Terminated) else SIGINT_EXIT
        what = "SIGTERM" if isinstance(exc, Terminated) else "Ctrl-C"
        print(f"[compare] {what}: pending runs cancelled, workers stopped, {args.out} left as it was",
              file=sys.stderr)  # fmt: skip
        return code
    finally:
        shutil.rmtree(staging, ignore_errors=True)  # gone after publish; left only by an error or a signal
        signal.signal(signal.SIGINT, signal.default_int_handler)


def _sweep_and_write(
    args: argparse.Namespace, scenarios: list[str], policies: list[str], skipped: list[str], staging: Path
) -> int:
    jobs = [
        Job(s, p, seed, args.time_scale, str(staging / "logs"))
        for s in scenarios
        for p in policies
        for seed in (args.seeds or get_scenario(s).seeds)
    ]
    where = f"Ray cluster at {args.address}" if args.address else f"{args.workers} worker(s), {args.backend}"
    print(f"[compare] {len(jobs)} runs: {len(scenarios)} scenarios x {len(policies)} policies on {where} "
          f"-> {args.out}", file=sys.stderr)  # fmt: skip
    t0 = time.perf_counter()
    try:
        runs, walls = run_sweep(
            jobs, workers=args.workers, progress=not args.no_progress, backend=args.backend, address=args.address
        )
    except ConnectionError as exc:
        print(f"[compare] error: {exc}", file=sys.stderr)
        return 1
    sweep_s = time.perf_counter() - t0
    for r in runs:
        if r["metrics"]["crashed"]:
            m = r["metrics"]
            print(f"[compare] {r['scenario']} / {r['policy']} / seed {r['seed']}: crashed at "
                  f"{m['crash_time_s']:.3f} s ({m['crash_reason']}){' - ' + r['error'] if r.get('error') else ''}",
                  file=sys.stderr)  # fmt: skip
    write_outputs(staging, runs, scenarios, policies, skipped, args, sweep_s, walls, t0)
    publish(staging, args.out)
    if getattr(args, "readme", None) is not None:
        path = _update_readme_atomically(args.readme, Path(args.out) / "README_table.md")
        print(f"[compare] wrote {path}", file=sys.stderr)
    print(f"[compare] outputs in {args.out}/ (complete)", file=sys.stderr)
    return 0


def _update_readme_atomically(readme: Path, table: Path) -> Path:
    """:func:`update_readme` on a copy beside ``readme``, then renamed over it."""
    tmp = readme.with_name(f".{readme.name}.partial-{os.getpid()}")
    shutil.copy2(readme, tmp)
    try:
        update_readme(tmp, table)
        os.replace(tmp, readme)
    finally:
        tmp.unlink(missing_ok=True)
    return readme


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
    """Write every output file into ``out`` (the staging folder), ``COMPLETE`` last, and list them."""
    from hexa_gym.evaluation.plots import make_figures

    paths = [write_summary(out, runs, versions(), args.time_scale), write_csv(out, runs)]
    figures = make_figures(out, runs, scenarios, policies)
    cmd = "python experiments/compare.py" + (" " + shlex.join(sys.argv[1:]) if sys.argv[1:] else "")
    meta = {
        "command": cmd,
        "time_scale": args.time_scale,
        "wall_s": time.perf_counter() - t0,
        "skipped": skipped,
        "descriptions": {p: POLICIES[p].description for p in policies},
    }
    paths.append(write_report(out, runs, scenarios, policies, figures, meta))
    paths.append(write_readme_table(out, runs, scenarios, policies, figures))
    final = getattr(args, "out", None)
    if final is not None:  # the table links its figures by paths from here: point them at --out, not the staging
        stage_rel, final_rel = (
            os.path.relpath(Path(d).absolute(), Path.cwd()).replace(os.sep, "/") for d in (out, final)
        )
        paths[-1].write_text(paths[-1].read_text().replace(f"{stage_rel}/", f"{final_rel}/"))
    timing = {
        "sweep_wall_s": round(sweep_s, 2),
        "total_wall_s": round(time.perf_counter() - t0, 2),
        "workers": args.workers,
        "backend": getattr(args, "backend", "processes"),
        "runs_wall_s": {k: (round(v, 2) if v == v else None) for k, v in sorted(walls.items())},  # NaN: run lost
    }
    (out / "timing.json").write_text(json.dumps(timing, indent=1) + "\n")
    finished = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    (out / COMPLETE).write_text(f"{cmd}\nfinished {finished}, {len(runs)} runs\n")
    for pth in [*paths, *figures]:
        print(f"[compare] wrote {pth.name if pth.parent == out else pth.relative_to(out)}", file=sys.stderr)
    print(f"[compare] done in {timing['total_wall_s']:.1f} s (sweep {sweep_s:.1f} s)", file=sys.stderr)
