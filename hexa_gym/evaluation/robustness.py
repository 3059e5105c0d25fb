"""Monte Carlo robustness maps on the vector engine: crash rate and RMS position error over parameter grids.

Three grids, each a ``cells x cells`` map over two factors, with ``airframes`` airframes per map (uniform
within each cell, drawn from ``seed``):

* ``mass_inertia``: true mass x [0.8, 1.5] and inertia x [0.5, 2.0] of the nominal airframe;
* ``tilt_kf``: true tilt alpha in [12, 28] deg and k_f x [0.8, 1.2];
* ``wind_noise``: eq. 41 wind shear amplitude in [0, 4] N and sensor noise x [0, 4] of the default
  ``SensorNoise`` standard deviations.

Every vehicle hovers at (0, 0, 1) m for ``duration`` s under the eq. 41 wind shear from t = 1 s (0.5 N in the
first two grids), applied by :class:`~hexa_gym.wrappers.vector.VectorWrenchSchedule` with the per-vehicle
amplitude, and sensor noise by :class:`~hexa_gym.wrappers.vector.VectorSensorNoise`. Controllers are built with
the *nominal* params (the mismatch is the point). A vehicle crashes if its episode terminates; its RMS position
error (true state, m) is taken over its steps until then, and a cell's RMS is the median over its surviving
airframes.

:func:`run_map` flies one (grid, controller) map, :func:`run_maps` all of them on processes or Ray,
:func:`summarize` turns the maps into the ``robustness.json`` record and :func:`write_outputs` writes it with
one PNG per grid (:func:`plot`). ``python experiments/robustness.py`` is the command line.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from hexa_gym.model.params import HexarotorParams

CONTROLLERS = ("adrc", "smc", "pd", "rl_residual")
"""The policies a map can fly (names of :data:`hexa_gym.evaluation.policies.POLICY_NAMES`, default gains)."""
WIND_START_S = 1.0
"""When the eq. 41 wind shear starts, s."""
NOMINAL_WIND_N = 0.5
"""Wind shear amplitude of the grids that do not vary it, N (the paper's)."""
HOVER = np.array([0.0, 0.0, 1.0])
"""The hover set point every vehicle holds, m (the env's default task)."""


@dataclass(frozen=True)
class Axis:
    """One factor of a map: ``name`` (what it changes), ``label`` (for the plot), range ``[low, high]``."""

    name: str
    label: str
    low: float
    high: float


GRIDS: dict[str, tuple[Axis, Axis]] = {
    "mass_inertia": (Axis("mass", "mass factor", 0.8, 1.5), Axis("inertia", "inertia factor", 0.5, 2.0)),
    "tilt_kf": (Axis("alpha_deg", "tilt alpha (deg)", 12.0, 28.0), Axis("k_f", "k_f factor", 0.8, 1.2)),
    "wind_noise": (Axis("wind", "wind shear amplitude (N)", 0.0, 4.0), Axis("noise", "sensor noise factor", 0.0, 4.0)),
}
"""The maps, each over two factors (x, y)."""


def draw(grid: str, airframes: int, cells: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Factor values (x, y) uniform within each cell, and each airframe's cell index (ix * cells + iy)."""
    rng = np.random.default_rng([seed, list(GRIDS).index(grid)])
    cell = np.arange(airframes) % (cells * cells)
    ix, iy = cell // cells, cell % cells
    ax, ay = GRIDS[grid]
    x = ax.low + (ix + rng.uniform(size=airframes)) / cells * (ax.high - ax.low)
    y = ay.low + (iy + rng.uniform(size=airframes)) / cells * (ay.high - ay.low)
    return x, y, cell


def true_params(grid: str, x: np.ndarray, y: np.ndarray, nominal: HexarotorParams) -> Any:
    """The :class:`~hexa_gym.vector.BatchParams` of the airframes at factors ``(x, y)`` of ``grid``."""
    from hexa_gym.vector import BatchParams

    n = len(x)
    if grid == "mass_inertia":
        return BatchParams.from_arrays(nominal, n, mass=nominal.mass * x, inertia=np.outer(y, nominal.inertia))
    if grid == "tilt_kf":
        return BatchParams.from_arrays(nominal, n, alpha_deg=x, k_f=nominal.k_f * y)
    return BatchParams.from_params(nominal, n)


def build_policy(name: str) -> Any:
    """The batched policy ``name`` of :data:`CONTROLLERS` with its default gains at the env's default rate."""
    import warnings

    from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy

    if name not in CONTROLLERS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")
    if name == "rl_residual":  # from the registry (the rl package registers it): built without an env
        from hexa_gym.evaluation.registry import get_policy

        return get_policy(name).build(None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return {"adrc": ADRCPolicy, "smc": SMCPolicy, "pd": PDPolicy}[name]()


def _wind(t: np.ndarray, state: Any, amplitude: np.ndarray, duration: float) -> np.ndarray:
    """Eq. 41 per vehicle: ``amplitude`` (N,) times the 1 N wind shear from :data:`WIND_START_S`, forces (N, 3)."""
    from hexa_gym.disturbances.schedules import wind_shear_force

    unit = wind_shear_force(t, amplitude=1.0, start=WIND_START_S, duration=duration)
    return amplitude[:, None] * unit


def check_map_args(airframes: int, cells: int, duration: float, seed: int) -> None:
    """``ValueError`` naming the argument unless ``cells >= 1``, ``airframes >= cells^2``, ``duration`` holds at
    least one control step and ``seed >= 0``."""
    from hexa_gym.model.params import DEFAULT_CONTROL_HZ

    if isinstance(cells, bool) or not isinstance(cells, int | np.integer) or cells < 1:
        raise ValueError(f"cells must be an integer >= 1 (cells per map axis), got {cells!r}")
    if isinstance(airframes, bool) or not isinstance(airframes, int | np.integer) or airframes < cells * cells:
        raise ValueError(f"airframes must be an integer >= cells^2 = {cells * cells} (one per cell), got {airframes!r}")
    dt = 1.0 / DEFAULT_CONTROL_HZ
    if not (isinstance(duration, int | float | np.integer | np.floating) and math.isfinite(duration)):
        raise ValueError(f"duration must be a finite number of seconds, got {duration!r}")
    if round(duration / dt) < 1:
        raise ValueError(f"duration must hold at least one control step ({dt:g} s), got {duration!r} s")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")


def run_map(grid: str, controller: str, airframes: int, cells: int, duration: float, seed: int) -> dict[str, Any]:
    """One (grid, controller) map: the factors, cell, crash flag and RMS error (m) of every airframe."""
    from hexa_gym.disturbances.sensor_noise import DEFAULT_STD_X1, DEFAULT_STD_X2
    from hexa_gym.vector import TiltedHexarotorVectorEnv
    from hexa_gym.wrappers.vector import VectorSensorNoise, VectorWrenchSchedule

    if grid not in GRIDS:
        raise ValueError(f"grid must be one of {', '.join(GRIDS)}, got {grid!r}")
    check_map_args(airframes, cells, duration, seed)
    nominal = HexarotorParams()
    x, y, cell = draw(grid, airframes, cells, seed)
    envs = TiltedHexarotorVectorEnv(airframes, duration=duration, true_params=true_params(grid, x, y, nominal))
    wind = x if grid == "wind_noise" else np.full(airframes, NOMINAL_WIND_N)
    noise = y if grid == "wind_noise" else np.zeros(airframes)
    windy = VectorWrenchSchedule(
        envs, fn=partial(_wind, amplitude=wind, duration=duration), source="WindShear", vectorized=True
    )
    # per-vehicle levels; vehicle i's noise comes from its own stream (seed + i), as SensorNoise's would
    noisy = VectorSensorNoise(windy, std_x1=np.outer(noise, DEFAULT_STD_X1), std_x2=np.outer(noise, DEFAULT_STD_X2))
    policy = build_policy(controller)
    obs, _ = noisy.reset(seed=seed)
    alive = np.ones(airframes, dtype=bool)
    sq_err = np.zeros(airframes)
    counted = np.zeros(airframes)
    steps = int(round(duration * envs.control_hz))
    t0 = time.perf_counter()
    for _ in range(steps):
        action, _ = policy.predict(obs)
        obs, _, terminated, _, _ = noisy.step(action)
        err = envs.true_state.position - HOVER
        sq_err += alive * np.sum(err * err, axis=1)
        counted += alive
        alive &= ~terminated
    return {
        "grid": grid,
        "controller": controller,
        "x": x.tolist(),
        "y": y.tolist(),
        "cell": cell.tolist(),
        "crashed": (~alive).tolist(),
        "rms_m": np.sqrt(sq_err / np.maximum(counted, 1)).tolist(),
        "wall_s": time.perf_counter() - t0,
    }


def _run_item(item: tuple[Any, ...]) -> dict[str, Any]:
    """:func:`run_map` on one ``(grid, controller, airframes, cells, duration, seed)`` tuple (a pool or Ray task)."""
    return run_map(*item)


def run_maps(
    grids: list[str],
    controllers: list[str],
    airframes: int,
    cells: int,
    duration: float,
    seed: int,
    workers: int = 2,
    backend: str = "processes",
    address: str | None = None,
    progress: bool = True,
) -> dict[tuple[str, str], dict[str, Any]]:
    """Every (grid, controller) map, on ``workers`` processes or Ray (one task per map), by (grid, controller).

    Ctrl-C or SIGTERM stops the pool at once (:func:`~hexa_gym.evaluation.workers.process_map`).
    """
    from tqdm import tqdm

    from hexa_gym.evaluation.workers import process_map

    check_map_args(airframes, cells, duration, seed)
    jobs = [(g, c) for g in grids for c in controllers]
    items = [(g, c, airframes, cells, duration, seed) for g, c in jobs]
    if backend == "ray" or address:
        from hexa_gym.evaluation.ray_backend import ray_map  # needs the ray extra (it says so if missing)

        done = ray_map(_run_item, items, workers=workers, address=address)
    else:
        done = process_map(_run_item, items, workers=workers)
    results: dict[tuple[str, str], dict[str, Any]] = {}
    for k, result in tqdm(done, total=len(items), desc="maps (grid x controller)", unit="map", disable=not progress):
        if isinstance(result, BaseException):
            raise RuntimeError(f"the task for {jobs[k]} failed: {result}") from result
        results[jobs[k]] = result
    return results


def cell_maps(job: dict[str, Any], cells: int) -> tuple[np.ndarray, np.ndarray]:
    """(crash rate, median RMS of survivors) per cell, shape (cells, cells) indexed [iy, ix]."""
    crash = np.full((cells, cells), np.nan)
    rms = np.full((cells, cells), np.nan)
    cell = np.array(job["cell"])
    crashed = np.array(job["crashed"])
    err = np.array(job["rms_m"])
    for c in range(cells * cells):
        sel = cell == c
        if sel.any():
            ix, iy = divmod(c, cells)
            crash[iy, ix] = crashed[sel].mean()
            ok = sel & ~crashed
            rms[iy, ix] = np.median(err[ok]) if ok.any() else np.nan
    return crash, rms


def summarize(results: dict[tuple[str, str], dict[str, Any]], settings: dict[str, Any]) -> dict[str, Any]:
    """The ``robustness.json`` record: ``settings`` (airframes, cells, duration_s, seed, wall_s, ...) and per grid
    its axes, PNG name and, per controller, the crash rate, the median RMS of survivors and the two cell maps."""
    cells = settings["cells"]
    record = dict(settings, grids={})
    for g in dict.fromkeys(g for g, _ in results):
        ax_x, ax_y = GRIDS[g]
        per: dict[str, Any] = {}
        for (gg, c), res in results.items():
            if gg != g:
                continue
            crash_map, rms_map = cell_maps(res, cells)
            crashed = np.array(res["crashed"])
            per[c] = {
                "crash_rate": float(np.mean(crashed)),
                "median_rms_m": None if crashed.all() else float(np.nanmedian(np.where(crashed, np.nan, res["rms_m"]))),
                "crash_rate_map": _nan_none(crash_map),
                "rms_map_m": _nan_none(rms_map),
                "wall_s": round(res["wall_s"], 1),
            }
        record["grids"][g] = {
            "x": {"name": ax_x.name, "label": ax_x.label, "range": [ax_x.low, ax_x.high]},
            "y": {"name": ax_y.name, "label": ax_y.label, "range": [ax_y.low, ax_y.high]},
            "png": f"robustness_{g}.png",
            "controllers": per,
        }
    return record


def write_outputs(out: Path, record: dict[str, Any]) -> list[Path]:
    """Write ``robustness.json`` and one PNG per grid into ``out``; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = replot(out, record)
    path = out / "robustness.json"
    path.write_text(json.dumps(record, indent=1))
    return [*paths, path]


def replot(out: Path, record: dict[str, Any]) -> list[Path]:
    """Draw the PNG of every grid of ``record`` into ``out`` (from the record alone)."""
    paths = []
    for g, rec in record["grids"].items():
        maps = {c: (_none_nan(r["crash_rate_map"]), _none_nan(r["rms_map_m"])) for c, r in rec["controllers"].items()}
        plot(g, maps, Path(out) / rec["png"])
        paths.append(Path(out) / rec["png"])
    return paths


def plot(grid: str, maps: dict[str, tuple[np.ndarray, np.ndarray]], path: Path) -> None:
    """Crash rate (top) and RMS error (bottom, mm, log scale) heat maps, one column per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    ax_x, ax_y = GRIDS[grid]
    names = list(maps)
    fig, axes = plt.subplots(2, len(names), figsize=(3.8 * len(names), 7.0), squeeze=False, layout="constrained")
    extent = (ax_x.low, ax_x.high, ax_y.low, ax_y.high)
    rms_all = 1e3 * np.concatenate([maps[n][1].ravel() for n in names])  # mm
    finite = rms_all[np.isfinite(rms_all) & (rms_all > 0)]
    norm = LogNorm(vmin=max(float(finite.min()), 0.1), vmax=float(finite.max())) if finite.size else None
    for j, name in enumerate(names):
        crash, rms = maps[name]
        im0 = axes[0, j].imshow(crash, origin="lower", extent=extent, aspect="auto", vmin=0, vmax=1, cmap="Reds")
        im1 = axes[1, j].imshow(1e3 * rms, origin="lower", extent=extent, aspect="auto", norm=norm)
        axes[0, j].set_title(f"{name}: crash rate")
        axes[1, j].set_title(f"{name}: RMS error (mm)")
        for row in (0, 1):
            axes[row, j].set_xlabel(ax_x.label)
            axes[row, j].set_ylabel(ax_y.label)
    fig.colorbar(im0, ax=axes[0, :].tolist(), shrink=0.8)
    fig.colorbar(im1, ax=axes[1, :].tolist(), shrink=0.8)
    fig.suptitle(f"Robustness map: {grid} (median RMS over survivors, log scale; white: all crashed)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _none_nan(rows: list[list[float | None]]) -> np.ndarray:
    return np.array([[np.nan if v is None else v for v in row] for row in rows], dtype=float)


def _nan_none(a: np.ndarray) -> list[list[float | None]]:
    return [[None if not math.isfinite(v) else round(float(v), 6) for v in row] for row in a]
