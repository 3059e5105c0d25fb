"""Monte Carlo robustness maps on the vector engine: crash rate and RMS error per controller over six grids.

Usage::

    python experiments/robustness.py --out results/robustness --docs docs/robustness.md   # the default run
    python experiments/robustness.py --out /tmp/rob --airframes 400 --duration 2 --controllers pd adrc

Argparse -> :func:`hexa_gym.evaluation.robustness.run_maps` -> write: the command line is
:func:`hexa_gym.evaluation.robustness.main` (also ``hexa-gym robustness``).
"""

from __future__ import annotations

import sys

from hexa_gym.evaluation.robustness import main

if __name__ == "__main__":
    sys.exit(main())
