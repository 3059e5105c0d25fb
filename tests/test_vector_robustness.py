"""experiments/robustness.py writes its JSON and heat maps (a tiny run; the figures are not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_robustness_writes_maps(tmp_path):
    subprocess.run(
        [sys.executable, str(ROOT / "experiments" / "robustness.py"), "--out", str(tmp_path), "--airframes", "8",
         "--cells", "2", "--duration", "0.2", "--controllers", "pd", "--grids", "mass_inertia", "wind_noise",
         "--workers", "1"],
        check=True, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    record = json.loads((tmp_path / "robustness.json").read_text())
    pd = record["grids"]["mass_inertia"]["controllers"]["pd"]
    assert len(pd["crash_rate_map"]) == 2 and pd["crash_rate"] == 0.0  # 0.2 s of hover: nobody crashes
    assert 0.0 < pd["median_rms_m"] < 0.05
    assert (tmp_path / "robustness_mass_inertia.png").stat().st_size > 10_000
