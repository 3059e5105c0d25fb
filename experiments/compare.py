"""Re-run the paper's case studies and the harder cases, and compare ADRC, SMC, PD, the RL residual and yours.

The same as ``hexa-gym compare`` (:mod:`hexa_gym.evaluation.cli`). Usage::

    python experiments/compare.py                      # the default set, into a fresh runs/<date-time>/
    python experiments/compare.py --scenarios paper_smc_comparison --policies adrc smc
    python experiments/compare.py --policy mypd=my_controllers:make_pd   # your controller beside the others
    python experiments/compare.py --study study.toml   # what to run, from a TOML file
    python experiments/compare.py --quick              # every time x 0.2, for tests
    python experiments/compare.py --engine vector      # every run of a policy as one batch of vehicles
    python experiments/compare.py --publish            # rewrite the tracked results/ and README.md's block
    python experiments/compare.py --backend ray        # one Ray task per run (--address HOST:PORT: a cluster)
    python experiments/compare.py --help

Writes ``summary.json``, ``metrics.csv``, ``report.md``, ``README_table.md``, ``timing.json``,
``figures/``, ``logs/`` and ``COMPLETE`` under ``--out`` (default: a fresh ``runs/<date-time>/``;
``results/`` with ``--publish``), replacing it whole once all are written.
"""

from __future__ import annotations

import sys

from hexa_gym.evaluation.cli import main

if __name__ == "__main__":
    sys.exit(main())
