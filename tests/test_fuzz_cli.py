"""Hypothesis fuzz of the two command lines' flags, in-process (issue 23, item 5): every flag set either parses
and reaches the sweep, or exits with status 2 naming a flag. No sweep is flown (compare.py stops at a missing
``--readme`` file, the last check; robustness.py's sweep, ``hexa_gym.evaluation.robustness.run.run_maps``, is replaced by a recorder)."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import math
import tempfile
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from hexa_gym.evaluation.cli import main as compare_main
from hexa_gym.evaluation.robustness import run as robustness_run  # its run_maps is what the command line calls

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("robustness_cli_fuzz", ROOT / "experiments" / "robustness.py")
robustness_cli = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(robustness_cli)


tokens = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**6), 10**6).map(str),
    st.sampled_from(["", "x", "1e-300", "0.05", "0.2", "1", "1.5", "-0", "nan", "inf", "0x10", "1_0", " 3"]),
)


def _run(main, argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    return code, err.getvalue()


@given(time_scale=tokens, workers=tokens, seeds=st.lists(tokens, max_size=3))
def test_compare_flags_exit_2_naming_a_flag(time_scale, workers, seeds) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["--time-scale", time_scale, "--workers", workers, "--policies", "pd", "--out", f"{tmp}/o",
                "--readme", f"{tmp}/missing.md"]  # fmt: skip
        if seeds:
            argv += ["--seeds", *seeds]
        code, err = _run(compare_main, argv)
        assert code == 2, err
        last = err.strip().splitlines()[-1]
        assert last.startswith("compare.py: error:") and ("--" in last or "unrecognized arguments" in last), last
        assert not Path(tmp, "o").exists()


@given(airframes=tokens, cells=tokens, duration=tokens, seed=tokens)
def test_robustness_flags_run_or_exit_2_naming_the_flag(airframes, cells, duration, seed) -> None:
    calls = []
    real = robustness_run.run_maps
    robustness_run.run_maps = lambda *a, **k: calls.append((a, k)) or {}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            argv = ["--out", f"{tmp}/r", "--airframes", airframes, "--cells", cells, "--duration", duration,
                    "--seed", seed, "--controllers", "pd", "--grids", "mass_inertia"]  # fmt: skip
            code, err = _run(robustness_cli.main, argv)
    finally:
        robustness_run.run_maps = real
    if code == 0:
        assert len(calls) == 1
        a = calls[0][0]
        n, c, d, s = a[2], a[3], a[4], a[5]
        assert c >= 1 and n >= c * c and math.isfinite(d) and round(d * 250) >= 1 and s >= 0
    else:
        assert code == 2 and not calls, err
        last = err.strip().splitlines()[-1]
        assert last.startswith("robustness.py: error:") and ("--" in last or "unrecognized arguments" in last), last
