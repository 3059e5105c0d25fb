"""Command line of the comparison (``hexa-gym compare``, ``python experiments/compare.py``): parse, check, sweep.

::

    hexa-gym compare                                               # every scenario x policy, into runs/<date-time>/
    hexa-gym compare --scenarios paper_wind_shear paper_smc_comparison --policies adrc smc
    hexa-gym compare --policy mypd=my_controllers:make_pd          # your controller beside the built-in ones
    hexa-gym compare --scenario gusty=my_cases:gusty_hover --policies adrc mypd=my_controllers:make_pd
    hexa-gym compare --study study.toml                            # the same from a file (hexa_gym.evaluation.study)
    hexa-gym compare --quick                                       # every time x 0.2 (tests)
    hexa-gym compare --engine vector                               # every run of a policy as one batch of vehicles
    hexa-gym compare --publish                                     # the tracked results/ and README.md's block
    hexa-gym compare --backend ray --address 127.0.0.1:6379        # one Ray task per run, on a cluster

The sweep itself is :func:`hexa_gym.evaluation.comparison.compare`, the same code as from a notebook. Every
argument is checked before any simulation starts; bad input (an unknown policy or scenario, a plug-in that does
not import or whose factory returns no ``predict``, an unknown key of a study file, an engine other than
``pybullet``/``vector``) exits with status 2 and one line naming it, and writes nothing.
``--quick`` is ``--time-scale 0.2``: every time of every scenario multiplied by 0.2
(:meth:`Scenario.scaled <hexa_gym.evaluation.scenario.Scenario.scaled>`), for tests, not the paper's timings.

Outputs go to a fresh ``runs/<YYYYmmdd-HHMMSS>/`` (or ``--out``): ``summary.json`` (with the git commit and
whether the tree was dirty), ``metrics.csv``, ``report.md``, ``README_table.md``, ``timing.json``,
``figures/*.png``, ``logs/*.npz`` and, written last, ``COMPLETE``. The tracked ``results/`` and the README's
results block change only with ``--publish`` (full-length runs only; ``--readme FILE`` for another README).

Outputs are written into a hidden folder beside ``--out`` (``.OUT.partial-PID``) and renamed into place
only once all are written, so ``--out`` always holds one whole sweep: an interrupted run leaves the
previous output as it was. Ctrl-C (SIGINT, to the process or its group) and SIGTERM stop a sweep within
seconds: the pending runs are cancelled, the workers terminated, the staging folder removed; the exit
status is 130 for SIGINT and 143 for SIGTERM. Workers also end when the sweep's process dies (SIGKILL
included), and the next sweep removes the staging folders that dead processes left (one line says so). A rerun
replaces a previous output whole (no stale logs or figures; folders that other scripts wrote there, such as
``sensing/`` and ``robustness/``, are kept); an existing ``--out`` that is neither empty nor a comparison
output (no ``summary.json``) is refused.
"""

from __future__ import annotations

import argparse
import shlex
import signal
import sys
from datetime import datetime
from pathlib import Path
from typing import Any

from hexa_gym.evaluation.comparison import (
    COMPLETE,
    check_names,
    check_out_dir,
    check_seeds,
    prepare,
    publish,
    remove_stale_staging,
    run,
)
from hexa_gym.evaluation.registry import policy_names
from hexa_gym.evaluation.runner import BACKENDS, ENGINES
from hexa_gym.evaluation.scenario import MIN_TIME_SCALE, QUICK_TIME_SCALE
from hexa_gym.evaluation.scenarios import SCENARIO_NAMES, scenario_names
from hexa_gym.evaluation.study import STUDY_KEYS, load_study
from hexa_gym.evaluation.workers import SIGINT_EXIT, SIGTERM_EXIT, Terminated, terminate_on_sigterm

__all__ = [
    "COMPLETE",
    "PUBLISH_OUT",
    "PUBLISH_README",
    "RUNS_DIR",
    "build_parser",
    "check_names",
    "check_out_dir",
    "check_seeds",
    "fresh_run_dir",
    "main",
    "publish",
    "remove_stale_staging",
]

RUNS_DIR = Path("runs")
"""Where a sweep writes without ``--out``: a fresh ``runs/<YYYYmmdd-HHMMSS>/`` (ignored by git)."""

PUBLISH_OUT = Path("results")
"""The tracked results folder, written only with ``--publish``."""

PUBLISH_README = Path("README.md")
"""The README whose results block ``--publish`` rewrites (``--readme FILE`` for another)."""


def fresh_run_dir(root: Path = RUNS_DIR) -> Path:
    """``root/<YYYYmmdd-HHMMSS>`` for now (local time), with ``-2``, ``-3`` ... if that already exists."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    path, k = root / stamp, 2
    while path.exists():
        path, k = root / f"{stamp}-{k}", k + 1
    return path


def build_parser(prog: str = "compare.py") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=prog,
        description="Re-run the paper's case studies and the harder cases; compare ADRC, SMC, PD, the RL residual "
        "and your own controllers.",
    )
    p.add_argument("--scenarios", nargs="+", metavar="NAME", help=f"subset of: {', '.join(SCENARIO_NAMES)}")
    p.add_argument(
        "--scenario",
        action="append",
        metavar="NAME=module:factory",
        help="add your own scenario: factory() returns a hexa_gym.evaluation.Scenario (repeatable)",
    )
    p.add_argument("--policies", nargs="+", metavar="NAME", help=f"subset of: {', '.join(policy_names())}")
    p.add_argument(
        "--policy",
        action="append",
        metavar="NAME=module:factory",
        help="add your own policy: factory(env) returns an object with the SB3 predict signature; the module is "
        "imported from the working directory or an installed package (repeatable)",
    )
    p.add_argument("--study", type=Path, metavar="FILE", help=f"a TOML study file; keys: {', '.join(STUDY_KEYS)}")
    p.add_argument(
        "--seeds", nargs="+", type=int, metavar="K", help="seeds for every scenario (default: each scenario's own)"
    )
    p.add_argument(
        "--engine",
        choices=ENGINES,
        help="pybullet (default: the reference engine) or vector (every run of a policy as one batch of vehicles)",
    )
    p.add_argument(
        "--engine-reference",
        type=Path,
        metavar="DIR",
        help="with --engine vector: the PyBullet sweep (its summary.json) that the report's Engines table compares "
        "with (default: the tracked results/, when present)",
    )
    p.add_argument(
        "--workers",
        type=int,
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
        help=f"output folder, replaced whole at the end (default: a fresh {RUNS_DIR}/<date-time>/)",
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
        default=None,
        help=f"the short test versions: --time-scale {QUICK_TIME_SCALE:g} (not the paper's timings)",
    )
    p.add_argument("--no-progress", action="store_true", default=None, help="no progress bar")
    p.add_argument(
        "--publish",
        action="store_true",
        help=f"write the tracked {PUBLISH_OUT}/ (or --out) and the results block of {PUBLISH_README} (or --readme); "
        "full-length runs only",
    )
    p.add_argument(
        "--readme",
        type=Path,
        metavar="FILE",
        help=f"with --publish: the README whose marked results block gets the table (default {PUBLISH_README})",
    )
    return p


def _settings(parser: argparse.ArgumentParser, args: argparse.Namespace) -> dict[str, Any]:
    """The arguments of :func:`~hexa_gym.evaluation.comparison.prepare`: the study file's, then the flags'."""
    study: dict[str, Any] = load_study(args.study) if args.study is not None else {}
    search = study.pop("search", [])
    flags = {
        "scenarios": args.scenarios,
        "policies": args.policies,
        "seeds": args.seeds,
        "engine": args.engine,
        "engine_reference": args.engine_reference,
        "out": args.out,
        "workers": args.workers,
        "time_scale": args.time_scale,
        "quick": args.quick,
        "backend": args.backend,
        "address": args.address,
        "progress": None if args.no_progress is None else not args.no_progress,
    }
    merged = {k: v for k, v in study.items()}
    merged.update({k: v for k, v in flags.items() if v is not None})
    if args.time_scale is not None:  # a flag's time scale wins over the study's quick, and the reverse
        merged.pop("quick", None)
    elif args.quick:
        merged.pop("time_scale", None)
    if args.policy:
        merged["policies"] = list(merged.get("policies") or policy_names()) + list(args.policy)
    if args.scenario:
        merged["scenarios"] = list(merged.get("scenarios") or scenario_names()) + list(args.scenario)
    if merged.get("address"):
        if merged.get("backend") == "processes":
            raise ValueError("--address joins a Ray cluster: it needs --backend ray (or no --backend)")
        merged["backend"] = "ray"
    merged.setdefault("workers", 2)
    merged.setdefault("engine", "pybullet")
    merged.setdefault("backend", "processes")
    if args.readme is not None and not args.publish:
        raise ValueError("--readme names the README that --publish rewrites: give --publish too")
    if args.publish:
        k = merged.get("time_scale", 1.0)
        shortened = isinstance(k, (int, float)) and MIN_TIME_SCALE <= k < 1.0  # a bad value is --time-scale's error
        if merged.get("quick") or shortened:
            raise ValueError("--publish writes the tracked results: full-length runs only (no --quick, --time-scale 1)")
        merged.setdefault("out", PUBLISH_OUT)
        merged["readme"] = args.readme if args.readme is not None else PUBLISH_README
    elif merged.get("out") is None:
        merged["out"] = fresh_run_dir()
    merged["search"] = search
    return merged


def main(argv: list[str] | None = None, prog: str = "compare.py", command: str | None = None) -> int:
    """Run the comparison; returns the exit status (bad input exits with status 2, a lost cluster 1,
    Ctrl-C 130, SIGTERM 143). ``prog`` names the command in messages, ``command`` (default
    ``python experiments/compare.py``) starts the command line recorded in the outputs."""
    parser = build_parser(prog)
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    line = f"{command or 'python experiments/compare.py'}{' ' + shlex.join(argv) if argv else ''}"
    try:
        settings = _settings(parser, args)
        plan = prepare(command=line, **settings)
    except (ValueError, RuntimeError) as exc:
        parser.error(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
    out = plan.out
    try:
        with terminate_on_sigterm():
            run(plan)
            return 0
    except ConnectionError as exc:
        print(f"[compare] error: {exc}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, Terminated) as exc:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not cut the clean-up short
        code = SIGTERM_EXIT if isinstance(exc, Terminated) else SIGINT_EXIT
        what = "SIGTERM" if isinstance(exc, Terminated) else "Ctrl-C"
        print(f"[compare] {what}: pending runs cancelled, workers stopped, {out} left as it was", file=sys.stderr)
        return code
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)


if __name__ == "__main__":
    sys.exit(main())
