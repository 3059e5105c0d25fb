"""Monte Carlo robustness maps on the vector engine: crash rate and RMS position error over parameter grids.

Usage::

    python experiments/robustness.py --out results/robustness            # 1000 airframes per grid and controller
    python experiments/robustness.py --out /tmp/rob --airframes 100 --duration 2 --controllers pd adrc

The grids, the flight and the scoring are in :mod:`hexa_gym.evaluation.robustness`; the command line (in
:mod:`hexa_gym.evaluation.robustness_cli`, also ``hexa-gym robustness``) parses and
checks the flags (a bad one exits with status 2 naming it), runs the maps and writes ``robustness.json`` and one
PNG per grid (crash rate and RMS error heat maps, one column per controller) into ``--out``. Ctrl-C or SIGTERM
stops the pool at once (exit status 130 or 143).
"""

from __future__ import annotations

import sys

from hexa_gym.evaluation.robustness_cli import build_parser, check_args, main

__all__ = ["build_parser", "check_args", "main"]

if __name__ == "__main__":
    sys.exit(main())
