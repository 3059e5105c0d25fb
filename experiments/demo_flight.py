"""A short demo flight (hover, a 1 N push, the drift), and videos of flights: :mod:`hexa_gym.evaluation.demo`.

Usage::

    python experiments/demo_flight.py                          # open-loop hover, 1 N push from t = 2 s
    python experiments/demo_flight.py --video out.mp4          # the same flight as a real-time mp4
    python experiments/demo_flight.py --video out.mp4 --policy adrc --scenario paper_tracking --quick
    python experiments/demo_flight.py --gif docs/assets/adrc_vs_smc_wind_shear.gif   # the README's GIF

The same as ``hexa-gym demo``.
"""

from __future__ import annotations

from hexa_gym.evaluation.demo import main

if __name__ == "__main__":
    main()
