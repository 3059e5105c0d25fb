"""Monte Carlo robustness maps on the vector engine: where each controller fails, against where physics says it must.

Six grids (:data:`~.grids.GRIDS`), each a ``cells x cells`` map over two factors with ``airframes`` airframes:
mass x inertia, tilt x ``k_f``, wind x sensor noise, sensor delay x update rate, a rotor's lost thrust x wind,
payload x centre-of-mass offset. Their ranges reach past the physical envelope (:mod:`.boundaries`: the mass
the thrust can no longer hold, the wind the tilt's lateral force cannot reject, the tilt below which it cannot),
which the heat maps draw. Every registered policy (:mod:`hexa_gym.evaluation.registry`, plug-ins included) is
built as the comparison builds it, tuned for the sensing model on the sensing grids (:mod:`.run`).

* :mod:`.grids`: axes, grids, draws, per-airframe :class:`~.grids.Conditions`;
* :mod:`.boundaries`: the envelope in closed form;
* :mod:`.run`: :func:`run_map` (one grid x controller) and :func:`run_maps` (all, on processes or Ray);
* :mod:`.report`: :func:`summarize` (``robustness.json``), :func:`write_outputs` (+ ``robustness.npz`` and the
  PNGs), :func:`replot`, the docs' captions;
* :func:`main`: the command line (``python experiments/robustness.py``, ``hexa-gym robustness``).
"""

from __future__ import annotations

from hexa_gym.evaluation.robustness.boundaries import (
    envelope,
    envelope_mesh,
    hover_holds,
    lateral_capacity,
    mass_boundary,
    thrust_limit_mass_factor,
    tilt_boundary,
)
from hexa_gym.evaluation.robustness.cli import main
from hexa_gym.evaluation.robustness.grids import GRIDS, Axis, Conditions, Grid, conditions, draw
from hexa_gym.evaluation.robustness.report import cell_maps, replot, summarize, write_outputs
from hexa_gym.evaluation.robustness.run import (
    DEFAULT_DURATION_S,
    FAIL_RADIUS_M,
    check_controller,
    check_map_args,
    controller_names,
    run_map,
    run_maps,
)

__all__ = [
    "DEFAULT_DURATION_S",
    "FAIL_RADIUS_M",
    "GRIDS",
    "Axis",
    "Conditions",
    "Grid",
    "cell_maps",
    "check_controller",
    "check_map_args",
    "conditions",
    "controller_names",
    "draw",
    "envelope",
    "envelope_mesh",
    "hover_holds",
    "lateral_capacity",
    "main",
    "mass_boundary",
    "replot",
    "run_map",
    "run_maps",
    "summarize",
    "thrust_limit_mass_factor",
    "tilt_boundary",
    "write_outputs",
]
