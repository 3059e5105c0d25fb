"""How long ``ADRCPolicy.for_sensing`` and ``SMCPolicy.for_sensing`` take over a grid of sensing delays and rates.

Prints one line per (policy, delay, rate) with the wall time and the process's CPU time (the wall time a quiet
machine would show: the tuner runs on one core), the value chosen and whether it warned, then the worst case per
policy with the machine load (``uptime``). The target (issue 23): at most 10 s for every model
``SensingModel`` accepts. Usage: ``python experiments/tuner_speed.py [--quick] [--control-hz 250]``.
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

DELAYS_S = (0.0, 0.004, 0.02, 0.064, 0.1, 0.26, 0.5, 1.0, 2.0, 5.0, 10.0)
"""Sensing delays, s: 0 up to 10 s, the largest ``SensingModel`` accepts."""
RATES_HZ = (1.0, 5.0, 20.0, 50.0, 100.0, 250.0, 1000.0)
"""Sensor rates, Hz, from 1 Hz to 1 kHz (above the control rate: a measurement every control step)."""
QUICK_DELAYS_S = (0.02, 0.26, 1.0, 10.0)
QUICK_RATES_HZ = (1.0, 20.0, 1000.0)


def _uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help=f"delays {QUICK_DELAYS_S} s x rates {QUICK_RATES_HZ} Hz")
    ap.add_argument("--std", type=float, default=0.01, help="position noise std (m)")
    ap.add_argument("--control-hz", type=float, default=250.0, help="control rate the tuner designs for (Hz)")
    args = ap.parse_args()
    delays, rates = (QUICK_DELAYS_S, QUICK_RATES_HZ) if args.quick else (DELAYS_S, RATES_HZ)
    print("uptime:", _uptime(), f"cpus={os.cpu_count()}", f"control_hz={args.control_hz:g}")
    worst: dict[str, tuple[float, str]] = {}
    worst_cpu: dict[str, tuple[float, str]] = {}
    try:
        for name, cls in (("ADRC", ADRCPolicy), ("SMC", SMCPolicy)):
            for delay in delays:
                for rate in rates:
                    model = SensingModel(std_x1=args.std, delay_s=delay, rate_hz=rate)
                    t0, c0 = time.perf_counter(), time.process_time()
                    with warnings.catch_warnings(record=True) as caught:
                        warnings.simplefilter("always")
                        policy = cls.for_sensing(model, control_hz=args.control_hz)
                    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
                    stable = policy.tuning.chosen.stable
                    print(f"{name:4s} delay={delay:6g} s rate={rate:6g} Hz: wall {dt:6.2f} s cpu {cpu:6.2f} s  "
                          f"value={policy.tuning.value:g}"
                          f"  stable={stable!s:5}  warnings={len(caught)}", flush=True)  # fmt: skip
                    where = f"delay={delay:g} s rate={rate:g} Hz"
                    if dt > worst.get(name, (-1.0, ""))[0]:
                        worst[name] = (dt, where)
                    if cpu > worst_cpu.get(name, (-1.0, ""))[0]:
                        worst_cpu[name] = (cpu, where)
    except KeyboardInterrupt:
        print("interrupted")
    for name, (dt, where) in worst.items():
        cpu, where_cpu = worst_cpu[name]
        print(f"worst {name}: wall {dt:.2f} s ({where}), cpu {cpu:.2f} s ({where_cpu}); target <= 10 s")
    print("uptime:", _uptime())


if __name__ == "__main__":
    main()
