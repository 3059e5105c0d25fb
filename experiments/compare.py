"""Re-run the paper's case studies and the harder cases, and compare ADRC, SMC, PD and the RL residual.

Usage::

    python experiments/compare.py                      # the default set (<= 10 min on 2 cores)
    python experiments/compare.py --scenarios paper_smc_comparison --policies adrc smc
    python experiments/compare.py --quick              # every time x 0.2, for tests (into runs/quick/)
    python experiments/compare.py --backend ray        # one Ray task per run (--address HOST:PORT: a cluster)
    python experiments/compare.py --help

Writes ``summary.json``, ``metrics.csv``, ``report.md``, ``README_table.md``, ``timing.json``,
``figures/``, ``logs/`` and ``COMPLETE`` under ``--out`` (default ``results/``), replacing it whole
once all are written. See :mod:`hexa_gym.evaluation.cli`.
"""

from __future__ import annotations

import sys

from hexa_gym.evaluation.cli import main

if __name__ == "__main__":
    sys.exit(main())
