"""How long ``ADRCPolicy.for_sensing`` and ``SMCPolicy.for_sensing`` take over a grid of sensing delays and rates.

Prints one line per (policy, delay, rate) with the wall time, whether it warned, and the worst case with the
machine load (``uptime``). Usage: ``python experiments/tuner_speed.py [--quick]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import time
import warnings

from hexa_gym.controllers.adrc import ADRCPolicy
from hexa_gym.controllers.smc import SMCPolicy
from hexa_gym.disturbances.sensing import SensingModel

DELAYS_S = (0.0, 0.004, 0.02, 0.1, 0.26, 0.5, 1.0, 2.0, 5.0, 10.0)
RATES_HZ = (None, 100.0, 20.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="delays 1 s and 10 s only")
    ap.add_argument("--std", type=float, default=0.01, help="position noise std (m)")
    args = ap.parse_args()
    delays = (1.0, 10.0) if args.quick else DELAYS_S
    print(
        "uptime:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip(), f"cpus={os.cpu_count()}"
    )
    worst = (0.0, "")
    for name, cls in (("ADRC", ADRCPolicy), ("SMC", SMCPolicy)):
        for delay in delays:
            for rate in RATES_HZ:
                model = SensingModel(std_x1=args.std, delay_s=delay, rate_hz=rate)
                t0 = time.perf_counter()
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    policy = cls.for_sensing(model)
                dt = time.perf_counter() - t0
                value = policy.tuning.value
                print(f"{name:4s} delay={delay:5g} s rate={rate!s:>5} Hz: {dt:7.2f} s  value={value:g}  "
                      f"warnings={len(caught)}", flush=True)  # fmt: skip
                if dt > worst[0]:
                    worst = (dt, f"{name} delay={delay:g} s rate={rate} Hz")
    print(f"worst: {worst[0]:.2f} s ({worst[1]})")
    print("uptime:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())


if __name__ == "__main__":
    main()
