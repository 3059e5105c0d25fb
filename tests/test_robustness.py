"""hexa_gym.evaluation.robustness, tested directly: the Monte Carlo maps against a closed form, and their checks."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.controllers.gains import FeedbackGains
from hexa_gym.evaluation.robustness import cell_maps, check_map_args, draw, run_map, summarize
from hexa_gym.model.params import GRAVITY


def test_pd_rms_on_the_mass_axis_is_the_steady_offset() -> None:
    """PD built for the nominal mass, flying f times that mass, settles (f - 1) g / kp_z low (its thrust is m0 (g +
    kp e)): the RMS over 4 s is that offset, less the first half-second's transient, plus the 0.5 N wind's share."""
    r = run_map("mass_inertia", "pd", airframes=8, cells=2, duration=4.0, seed=0)
    f, rms = np.array(r["x"]), np.array(r["rms_m"])
    offset = np.abs(f - 1.0) * GRAVITY / FeedbackGains().kp[2]
    far = np.abs(f - 1.0) > 0.08  # near f = 1 the wind's lateral error dominates
    assert far.sum() >= 5 and not any(r["crashed"])
    assert_allclose(rms[far], offset[far], rtol=0.15)
    order = np.argsort(offset[far])
    assert np.all(np.diff(rms[far][order]) > 0)  # more mismatch, more error
    crash, med = cell_maps(r, 2)
    assert_allclose(crash, 0.0)
    rec = summarize({("mass_inertia", "pd"): r}, {"airframes": 8, "cells": 2})
    assert_allclose(rec["grids"]["mass_inertia"]["controllers"]["pd"]["median_rms_m"], np.median(rms))


def test_draws_fill_every_cell_uniformly_and_repeat_from_the_seed() -> None:
    x, y, cell = draw("tilt_kf", 40, 2, seed=3)
    assert_allclose(np.bincount(cell), 10)
    assert np.all((x >= 12.0) & (x <= 28.0)) and np.all((y >= 0.8) & (y <= 1.2))
    assert np.array_equal(x, draw("tilt_kf", 40, 2, seed=3)[0])
    assert not np.array_equal(x, draw("tilt_kf", 40, 2, seed=4)[0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cells": 0}, "cells must be an integer >= 1"),
        ({"cells": -1}, "cells must be an integer >= 1"),
        ({"airframes": 3}, "airframes must be an integer >= cells"),
        ({"duration": 0.001}, "duration must hold at least one control step"),
        ({"duration": float("nan")}, "duration must be a finite number"),
        ({"seed": -1}, "seed must be an integer >= 0"),
    ],
)
def test_map_arguments_are_checked_naming_the_argument(kwargs, match) -> None:
    args = {"airframes": 4, "cells": 2, "duration": 1.0, "seed": 0} | kwargs
    with pytest.raises(ValueError, match=match):
        check_map_args(**args)
    with pytest.raises(ValueError, match=match):
        run_map("mass_inertia", "pd", **args)


def test_unknown_grid_or_controller_is_refused() -> None:
    with pytest.raises(ValueError, match="grid must be one of"):
        run_map("nope", "pd", 4, 2, 1.0, 0)
    with pytest.raises(ValueError, match="controller must be one of"):
        run_map("mass_inertia", "lqr", 4, 2, 1.0, 0)
