"""experiments/speed_vs_ref.py runs against another tree and ends with its JSON line (figures are not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_speed_vs_ref_measures_every_tree_and_figure():
    out = subprocess.run(
        [sys.executable, str(ROOT / "experiments" / "speed_vs_ref.py"), f"--ref=same={ROOT}", "--rounds", "1"]
        + ["--steps", "40", "--repeats", "1"],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    ).stdout
    record = json.loads(out.strip().splitlines()[-1])
    figures = {"step_240", "step_1000_250", "pd", "adrc", "smc"}
    assert set(record["medians_us"]) == {"same", "this"}
    for label in ("same", "this"):
        assert set(record["medians_us"][label]) == figures
        assert all(v > 0 for v in record["medians_us"][label].values())
    assert "fastest round" in out
