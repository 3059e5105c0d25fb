"""Only the paper's section 5 case studies (an alias of ``compare.py --scenarios paper_*``).

Usage::

    python experiments/reproduce_paper.py [--policies adrc smc] [--out results/paper] [--quick]

Any ``compare.py`` option may be given; ``--scenarios`` defaults to the six ``paper_*`` cases.
"""

from __future__ import annotations

import sys

from hexa_gym.evaluation.cli import main
from hexa_gym.evaluation.scenarios import PAPER_SCENARIOS

if __name__ == "__main__":
    argv = sys.argv[1:]
    if "--scenarios" not in argv:
        argv = ["--scenarios", *PAPER_SCENARIOS, *argv]
    sys.exit(main(argv))
