"""The maps' grids: two factors each, the conditions they set per airframe, and the draws.

Every airframe of a map flies under one :class:`Conditions` row: its true airframe (mass, inertia, tilt, ``k_f``
factors), eq. 41's wind amplitude, its sensing (noise factor, delay, rate), a rotor fault and a payload. A grid
sets two of these fields from its two :class:`Axis` and leaves the others at their nominal values
(:data:`NOMINAL`). The ranges reach past the physical envelope (:mod:`.boundaries`), so every map shows where its
controllers fail.

Draws: ``airframes`` airframes fill the ``cells x cells`` cells in turn; within its cell an airframe's factor
is uniform, except on a *sensing* axis (noise, delay, rate), where every airframe of the cell gets the cell's
centre value: the controllers are told the sensing model exactly, one tuned policy per cell, as the comparison
tunes one per scenario. A delay is rounded to whole control steps (the sensor's own rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Axis:
    """One factor of a map.

    Attributes
    ----------
    name:
        The :class:`Conditions` field it sets.
    label:
        Axis label of the plots (with its unit).
    low, high:
        The range, in the label's unit; ``low < high`` (``ValueError`` naming the axis otherwise).
    to_si:
        Factor from the label's unit to the field's (1e-3 for a delay in ms).
    centred:
        A sensing axis: every airframe of a cell gets the cell's centre value (see the module doc).
    """

    name: str
    label: str
    low: float
    high: float
    to_si: float = 1.0
    centred: bool = False

    def __post_init__(self) -> None:
        for end in ("low", "high"):
            v = getattr(self, end)
            if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating) or not math.isfinite(v):
                raise ValueError(f"axis {self.name!r}: {end} must be a finite number, got {v!r}")
        if not self.low < self.high:
            raise ValueError(f"axis {self.name!r}: low must be < high, got low={self.low!r}, high={self.high!r}")
        if self.name not in {f.name for f in fields(Conditions)}:
            raise ValueError(
                f"axis name must be a Conditions field ({', '.join(Conditions.names())}), got {self.name!r}"
            )

    def with_range(self, low: float, high: float) -> Axis:
        """This axis over ``[low, high]`` (checked)."""
        return replace(self, low=low, high=high)


@dataclass
class Conditions:
    """What each of N airframes flies under: one array (N,) per field (docs/robustness.md).

    Attributes
    ----------
    mass_factor, inertia_factor, k_f_factor:
        True mass, inertia (all three moments) and thrust constant over the nominal airframe's.
    alpha_deg:
        True rotor tilt, deg.
    wind_n:
        Eq. 41 wind shear amplitude, N per axis (the force is ``(+-A, +-A, 0)``).
    noise_factor:
        Sensor noise std over the default ``SensorNoise`` std (0: exact sensing); ``delay_s``, ``rate_hz``
        (0: every control step) set the rest of the sensing model, on the ``rotors`` preset when nonzero.
    fault_fraction, fault_rotor:
        Lost thrust fraction of rotor ``fault_rotor`` (0-based) from the disturbance start.
    payload_kg, com_offset_m:
        A point mass picked up at the disturbance start at ``com_offset_m`` along body x.
    """

    mass_factor: Array
    inertia_factor: Array
    alpha_deg: Array
    k_f_factor: Array
    wind_n: Array
    noise_factor: Array
    delay_s: Array
    rate_hz: Array
    fault_fraction: Array
    fault_rotor: NDArray[np.int64]
    payload_kg: Array
    com_offset_m: Array

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    @classmethod
    def nominal(cls, n: int) -> Conditions:
        """N airframes at :data:`NOMINAL`."""
        return cls(**{k: np.full(n, v, dtype=np.int64 if k == "fault_rotor" else float) for k, v in NOMINAL.items()})

    def __len__(self) -> int:
        return len(self.mass_factor)

    def row(self, i: int) -> dict[str, float]:
        """Airframe ``i``'s conditions as plain numbers."""
        return {k: getattr(self, k)[i].item() for k in self.names()}

    def select(self, ids: NDArray[np.intp]) -> Conditions:
        """The airframes ``ids``."""
        return Conditions(**{k: getattr(self, k)[ids] for k in self.names()})


NOMINAL: dict[str, float] = {
    "mass_factor": 1.0,
    "inertia_factor": 1.0,
    "alpha_deg": 20.0,
    "k_f_factor": 1.0,
    "wind_n": 0.5,
    "noise_factor": 0.0,
    "delay_s": 0.0,
    "rate_hz": 0.0,
    "fault_fraction": 0.0,
    "fault_rotor": 0,
    "payload_kg": 0.0,
    "com_offset_m": 0.0,
}
"""The conditions a grid does not vary: the nominal airframe, the paper's 0.5 N wind shear, exact sensing."""


@dataclass(frozen=True)
class Grid:
    """A map over two factors (x, y) and what it shows.

    ``sensing``: the sensing model family, ``"default"`` (the ``SensorNoise`` default std times the noise factor)
    or ``"rotors"`` (the ``rotors`` preset with the delay and rate of the cell); ``None`` for exact sensing.
    ``fault``: whether a rotor fault is drawn (which rotor, per airframe). ``about``: one line for the docs.
    ``max_cells``: the most cells per axis the grid takes (a sensing grid tunes one policy per cell, and the
    tuner takes seconds per model), whatever the run asks.
    """

    name: str
    x: Axis
    y: Axis
    about: str
    sensing: str | None = None
    fault: bool = False
    fixed: dict[str, float] = field(default_factory=dict)
    max_cells: int | None = None

    def cells(self, requested: int) -> int:
        """The cells per axis of this grid for a run that asks for ``requested``."""
        return requested if self.max_cells is None else min(requested, self.max_cells)


GRIDS: dict[str, Grid] = {
    g.name: g
    for g in (
        Grid(
            "mass_inertia",
            Axis("mass_factor", "mass factor", 0.1, 5.25),
            Axis("inertia_factor", "inertia factor", 0.5, 2.0),
            "true mass and inertia over the nominal airframe's (controllers keep the nominal model)",
        ),
        Grid(
            "tilt_kf",
            Axis("alpha_deg", "rotor tilt alpha (deg)", 1.0, 30.0),
            Axis("k_f_factor", "k_f factor", 0.25, 1.2),
            "true rotor tilt and thrust constant (controllers allocate for 20 deg and the nominal k_f)",
        ),
        Grid(
            "wind_noise",
            Axis("wind_n", "wind shear amplitude (N per axis)", 0.0, 4.0),
            Axis("noise_factor", "sensor noise factor", 0.0, 4.0, centred=True),
            "eq. 41 wind against sensor noise (x the SensorNoise default std); controllers tuned per noise level",
            sensing="default",
        ),
        Grid(
            "delay_rate",
            Axis("delay_s", "sensor delay (ms)", 0.0, 60.0, to_si=1e-3, centred=True),
            Axis("rate_hz", "sensor update rate (Hz)", 20.0, 250.0, centred=True),
            "the rotors sensing preset's delay and update rate; controllers tuned per cell",
            sensing="rotors",
            max_cells=4,
        ),
        Grid(
            "fault_wind",
            Axis("fault_fraction", "rotor thrust lost (fraction)", 0.0, 1.0),
            Axis("wind_n", "wind shear amplitude (N per axis)", 0.0, 3.0),
            "one rotor (drawn per airframe) loses a fraction of its thrust, against eq. 41 wind",
            fault=True,
        ),
        Grid(
            "payload_com",
            Axis("payload_kg", "payload (kg)", 0.0, 8.0),
            Axis("com_offset_m", "payload offset along body x (m)", 0.0, 0.5),
            "a point mass picked up at the disturbance start, offset from the centre of mass",
        ),
    )
}
"""The maps, by name."""


def check_grid(grid: str | Grid) -> Grid:
    """The :class:`Grid` named ``grid`` (or ``grid`` itself); ``ValueError`` naming it and the known ones."""
    if isinstance(grid, Grid):
        return grid
    if grid not in GRIDS:
        raise ValueError(f"grid must be one of {', '.join(GRIDS)}, got {grid!r}")
    return GRIDS[grid]


def cell_centres(axis: Axis, cells: int) -> Array:
    """The centres of the ``cells`` cells of ``axis``, in its unit."""
    return axis.low + (np.arange(cells) + 0.5) / cells * (axis.high - axis.low)


def draw(grid: str | Grid, airframes: int, cells: int, seed: int) -> tuple[Array, Array, NDArray[np.int64]]:
    """Factor values (x, y) of ``airframes`` airframes in the axes' units and each one's cell
    (``ix * cells + iy``): cells in turn, uniform within a cell, a sensing axis at the cell centre."""
    g = check_grid(grid)
    rng = np.random.default_rng([seed, list(GRIDS).index(g.name) if g.name in GRIDS else len(GRIDS)])
    cell = np.arange(airframes) % (cells * cells)
    ix, iy = cell // cells, cell % cells
    u = rng.uniform(size=(2, airframes))
    out = []
    for axis, i, ui in ((g.x, ix, u[0]), (g.y, iy, u[1])):
        frac = (i + (0.5 if axis.centred else ui)) / cells
        out.append(axis.low + frac * (axis.high - axis.low))
    return out[0], out[1], cell


def conditions(
    grid: str | Grid, x: Array, y: Array, seed: int = 0, control_dt: float = 1.0 / 250.0, n_rotors: int = 6
) -> Conditions:
    """The :class:`Conditions` of airframes at factors ``(x, y)`` of ``grid`` (axes' units). A fault grid draws
    each airframe's faulty rotor from ``seed``; a delay is rounded to whole steps of ``control_dt`` s."""
    g = check_grid(grid)
    n = len(x)
    c = Conditions.nominal(n)
    for k, v in g.fixed.items():
        getattr(c, k)[:] = v
    for axis, values in ((g.x, x), (g.y, y)):
        si = np.asarray(values, dtype=float) * axis.to_si
        if axis.name == "delay_s":
            si = np.round(si / control_dt) * control_dt
        setattr(c, axis.name, si)
    if g.fault:
        c.fault_rotor = np.random.default_rng([seed, 6, 1]).integers(0, n_rotors, size=n)
    return c
