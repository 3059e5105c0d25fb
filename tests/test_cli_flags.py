"""The two command lines refuse out-of-range flags with exit status 2 naming the flag (issue 23, items 15-16)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from hexa_gym.evaluation.cli import main as compare_main

ROOT = Path(__file__).resolve().parents[1]


def _robustness_main():
    spec = importlib.util.spec_from_file_location("robustness_cli", ROOT / "experiments" / "robustness.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main


@pytest.mark.parametrize("value", ["1e-300", "0", "-1", "0.01", "1.5", "nan", "inf"])
def test_compare_refuses_a_time_scale_out_of_range(value, tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        compare_main(["--time-scale", value, "--out", str(tmp_path / "o"), "--policies", "pd"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--time-scale must be a number in [0.05, 1]" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--cells", "0"], "--cells must be an integer >= 1"),
        (["--cells", "-1"], "--cells must be an integer >= 1"),
        (["--duration", "0.001"], "--duration must hold at least one control step"),
        (["--duration", "nan"], "--duration must be a finite number"),
        (["--seed", "-1"], "--seed must be an integer >= 0"),
        (["--airframes", "3", "--cells", "2"], "--airframes must be an integer >= cells^2 = 4"),
        (["--workers", "0"], "--workers must be >= 1"),
    ],
)
def test_robustness_refuses_bad_flags_naming_them(flags, message, tmp_path, capsys) -> None:
    main = _robustness_main()
    with pytest.raises(SystemExit) as exc:
        main(["--out", str(tmp_path / "r"), *flags])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
