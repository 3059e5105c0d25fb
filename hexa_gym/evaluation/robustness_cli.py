"""Command line of the robustness maps (``hexa-gym robustness``, ``python experiments/robustness.py``).

Usage::

    hexa-gym robustness --out results/robustness            # 1000 airframes per grid and controller
    hexa-gym robustness --out /tmp/rob --airframes 100 --duration 2 --controllers pd adrc

The grids, the flight and the scoring are in :mod:`hexa_gym.evaluation.robustness`; this module parses and
checks the flags (a bad one exits with status 2 naming it), runs the maps and writes ``robustness.json`` and one
PNG per grid (crash rate and RMS error heat maps, one column per controller) into ``--out``. Ctrl-C or SIGTERM
stops the pool at once (exit status 130 or 143).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from hexa_gym.evaluation.robustness import (
    CONTROLLERS,
    GRIDS,
    check_map_args,
    replot,
    run_maps,
    summarize,
    write_outputs,
)
from hexa_gym.evaluation.workers import SIGINT_EXIT, SIGTERM_EXIT, Terminated, terminate_on_sigterm

DESCRIPTION = (
    "Monte Carlo robustness maps on the vector engine: crash rate and RMS position error over parameter grids."
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="robustness.py", description=DESCRIPTION)
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--airframes", type=int, default=1000, help="airframes per grid and controller (default 1000)")
    parser.add_argument("--cells", type=int, default=10, help="cells per map axis, >= 1 (default 10)")
    parser.add_argument(
        "--duration", type=float, default=5.0, help="episode length in s, >= one control step (default 5)"
    )
    parser.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS)
    parser.add_argument("--grids", nargs="+", default=list(GRIDS), choices=list(GRIDS))
    parser.add_argument("--workers", type=int, default=2, help="processes, or CPUs of a local Ray (default 2)")
    parser.add_argument(
        "--backend", choices=("processes", "ray"), default="processes",
        help="local processes (default) or Ray: each grid x controller batch of airframes is one Ray task",
    )  # fmt: skip
    parser.add_argument("--address", metavar="HOST:PORT", help="join the Ray cluster there (implies --backend ray)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draws and the noise, >= 0 (default 0)")
    parser.add_argument("--replot", action="store_true", help="only redraw the PNGs from DIR/robustness.json")
    return parser


def check_args(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """``parser.error`` (exit status 2) naming the flag for a value the maps cannot use."""
    try:
        check_map_args(args.airframes, args.cells, args.duration, args.seed)
    except ValueError as exc:
        name = str(exc).split(" ", 1)[0]
        parser.error(f"--{name} {str(exc).split(' ', 1)[1]}")
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")


def main(argv: list[str] | None = None) -> int:
    """Run the maps (or ``--replot``); returns the exit status (a bad flag exits with status 2 naming it, Ctrl-C
    130, SIGTERM 143)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.replot:
        replot(args.out, json.loads((args.out / "robustness.json").read_text()))
        return 0
    check_args(parser, args)
    backend = "ray" if args.address or args.backend == "ray" else "processes"
    t0 = time.perf_counter()
    try:
        with terminate_on_sigterm():
            results = run_maps(args.grids, args.controllers, args.airframes, args.cells, args.duration, args.seed,
                               workers=args.workers, backend=backend, address=args.address)  # fmt: skip
    except (KeyboardInterrupt, Terminated) as exc:
        print("[robustness] stopped: pending maps cancelled, workers stopped, nothing written", file=sys.stderr)
        return SIGTERM_EXIT if isinstance(exc, Terminated) else SIGINT_EXIT
    wall = time.perf_counter() - t0
    settings = {"airframes": args.airframes, "cells": args.cells, "duration_s": args.duration, "seed": args.seed,
                "wall_s": round(wall, 1), "workers": args.workers, "backend": backend}  # fmt: skip
    record = summarize(results, settings)
    write_outputs(args.out, record)
    print(f"{len(results)} maps x {args.airframes} airframes in {wall:.0f} s on {args.workers} workers "
          f"({os.cpu_count()} cores)")  # fmt: skip
    for g, rec in record["grids"].items():
        for c, r in rec["controllers"].items():
            rms = "n/a" if r["median_rms_m"] is None else f"{1e3 * r['median_rms_m']:.1f} mm"
            print(f"  {g:13s} {c:12s} crash rate {r['crash_rate']:6.1%}   median RMS {rms}   ({r['wall_s']} s)")
    return 0
