"""Monte Carlo robustness maps on the vector engine: crash rate and RMS position error over parameter grids.

Usage::

    python experiments/robustness.py --out results/robustness            # 1000 airframes per grid and controller
    python experiments/robustness.py --out /tmp/rob --airframes 100 --duration 2 --controllers pd adrc

Three grids, each a ``cells x cells`` map over two factors, with ``--airframes`` airframes per map (uniform
within each cell, drawn from ``--seed``):

* ``mass_inertia``: true mass x [0.8, 1.5] and inertia x [0.5, 2.0] of the nominal airframe;
* ``tilt_kf``: true tilt alpha in [12, 28] deg and k_f x [0.8, 1.2];
* ``wind_noise``: eq. 41 wind shear amplitude in [0, 4] N and sensor noise x [0, 4] of the default
  ``SensorNoise`` standard deviations.

Every vehicle hovers at (0, 0, 1) m for ``--duration`` s under the eq. 41 wind shear from t = 1 s (0.5 N in the
first two grids). Controllers are built with the *nominal* params (the mismatch is the point). A vehicle
crashes if its episode terminates; its RMS position error (true state, m) is taken over its steps until then,
and a cell's RMS is the median over its surviving airframes. Outputs in ``--out``: ``robustness.json`` and one
PNG per grid (crash rate and RMS error heat maps, one column per controller).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from hexa_gym.disturbances.schedules import wind_shear_force
from hexa_gym.disturbances.sensor_noise import DEFAULT_STD_X1, DEFAULT_STD_X2
from hexa_gym.model.params import HexarotorParams
from hexa_gym.vector import BatchParams, TiltedHexarotorVectorEnv
from hexa_gym.wrappers.vector import VectorSensorNoise

CONTROLLERS = ("adrc", "smc", "pd", "rl_residual")
WIND_START_S = 1.0
NOMINAL_WIND_N = 0.5


@dataclass(frozen=True)
class Axis:
    name: str
    label: str
    low: float
    high: float


GRIDS: dict[str, tuple[Axis, Axis]] = {
    "mass_inertia": (Axis("mass", "mass factor", 0.8, 1.5), Axis("inertia", "inertia factor", 0.5, 2.0)),
    "tilt_kf": (Axis("alpha_deg", "tilt alpha (deg)", 12.0, 28.0), Axis("k_f", "k_f factor", 0.8, 1.2)),
    "wind_noise": (Axis("wind", "wind shear amplitude (N)", 0.0, 4.0), Axis("noise", "sensor noise factor", 0.0, 4.0)),
}


def draw(grid: str, airframes: int, cells: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Factor values (x, y) uniform within each cell, and each airframe's cell index (ix * cells + iy)."""
    rng = np.random.default_rng([seed, list(GRIDS).index(grid)])
    cell = np.arange(airframes) % (cells * cells)
    ix, iy = cell // cells, cell % cells
    ax, ay = GRIDS[grid]
    x = ax.low + (ix + rng.uniform(size=airframes)) / cells * (ax.high - ax.low)
    y = ay.low + (iy + rng.uniform(size=airframes)) / cells * (ay.high - ay.low)
    return x, y, cell


def true_params(grid: str, x: np.ndarray, y: np.ndarray, nominal: HexarotorParams) -> BatchParams:
    n = len(x)
    if grid == "mass_inertia":
        return BatchParams.from_arrays(nominal, n, mass=nominal.mass * x, inertia=np.outer(y, nominal.inertia))
    if grid == "tilt_kf":
        return BatchParams.from_arrays(nominal, n, alpha_deg=x, k_f=nominal.k_f * y)
    return BatchParams.from_params(nominal, n)


def build_policy(name: str):
    import warnings

    from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy

    if name == "rl_residual":
        import torch

        from hexa_gym.rl import ResidualPolicy

        torch.set_num_threads(1)
        return ResidualPolicy.load()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return {"adrc": ADRCPolicy, "smc": SMCPolicy, "pd": PDPolicy}[name]()


def run_job(grid: str, controller: str, airframes: int, cells: int, duration: float, seed: int) -> dict:
    """One (grid, controller) map: crash flags and RMS errors of every airframe."""
    nominal = HexarotorParams()
    x, y, cell = draw(grid, airframes, cells, seed)
    envs = TiltedHexarotorVectorEnv(airframes, duration=duration, true_params=true_params(grid, x, y, nominal))
    wind = x if grid == "wind_noise" else np.full(airframes, NOMINAL_WIND_N)
    noise = y if grid == "wind_noise" else np.zeros(airframes)
    # per-vehicle levels; vehicle i's noise comes from its own stream (seed + i), as SensorNoise's would
    noisy = VectorSensorNoise(envs, std_x1=np.outer(noise, DEFAULT_STD_X1), std_x2=np.outer(noise, DEFAULT_STD_X2))
    policy = build_policy(controller)
    obs, _ = noisy.reset(seed=seed)
    alive = np.ones(airframes, dtype=bool)
    sq_err = np.zeros(airframes)
    counted = np.zeros(airframes)
    steps = int(round(duration * envs.control_hz))
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * envs.control_dt
        unit = wind_shear_force(t, amplitude=1.0, start=WIND_START_S, duration=duration)  # eq. 41 per newton
        envs.set_external_wrench("WindShear", wind[:, None] * unit[None, :])
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = noisy.step(action)
        err = envs.true_state.position - np.array([0.0, 0.0, 1.0])
        sq_err += alive * np.sum(err * err, axis=1)
        counted += alive
        alive &= ~terminated
        if k == steps - 1:
            assert truncated[alive].all()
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


def _run_item(item: tuple) -> dict:
    """:func:`run_job` on one ``(grid, controller, airframes, cells, duration, seed)`` tuple (a Ray task)."""
    return run_job(*item)


def cell_maps(job: dict, cells: int) -> tuple[np.ndarray, np.ndarray]:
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


def plot(grid: str, maps: dict[str, tuple[np.ndarray, np.ndarray]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax_x, ax_y = GRIDS[grid]
    names = list(maps)
    fig, axes = plt.subplots(2, len(names), figsize=(3.8 * len(names), 7.0), squeeze=False, layout="constrained")
    extent = (ax_x.low, ax_x.high, ax_y.low, ax_y.high)
    from matplotlib.colors import LogNorm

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--airframes", type=int, default=1000, help="airframes per grid and controller (default 1000)")
    parser.add_argument("--cells", type=int, default=10, help="cells per map axis (default 10)")
    parser.add_argument("--duration", type=float, default=5.0, help="episode length in s (default 5)")
    parser.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS)
    parser.add_argument("--grids", nargs="+", default=list(GRIDS), choices=list(GRIDS))
    parser.add_argument("--workers", type=int, default=2, help="processes, or CPUs of a local Ray (default 2)")
    parser.add_argument(
        "--backend", choices=("processes", "ray"), default="processes",
        help="local processes (default) or Ray: each grid x controller batch of airframes is one Ray task",
    )  # fmt: skip
    parser.add_argument("--address", metavar="HOST:PORT", help="join the Ray cluster there (implies --backend ray)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--replot", action="store_true", help="only redraw the PNGs from DIR/robustness.json")
    args = parser.parse_args()
    if args.replot:
        record = json.loads((args.out / "robustness.json").read_text())
        for g, rec in record["grids"].items():
            maps = {
                c: (_none_nan(r["crash_rate_map"]), _none_nan(r["rms_map_m"])) for c, r in rec["controllers"].items()
            }
            plot(g, maps, args.out / rec["png"])
        return
    if args.airframes < args.cells**2:
        parser.error(f"--airframes must be >= cells^2 = {args.cells**2} (one airframe per cell at least)")
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    jobs = [(g, c) for g in args.grids for c in args.controllers]
    results: dict[tuple[str, str], dict] = {}
    if args.address or args.backend == "ray":
        from hexa_gym.evaluation.ray_backend import ray_map  # needs the ray extra (it says so if missing)

        items = [(g, c, args.airframes, args.cells, args.duration, args.seed) for g, c in jobs]
        done = ray_map(_run_item, items, workers=args.workers, address=args.address)
        for k, result in tqdm(done, total=len(items), desc="maps (grid x controller, ray)", unit="map"):
            if isinstance(result, BaseException):
                raise RuntimeError(f"the Ray task for {jobs[k]} failed: {result}") from result
            results[jobs[k]] = result
    else:
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            futures = {
                pool.submit(run_job, g, c, args.airframes, args.cells, args.duration, args.seed): (g, c)
                for g, c in jobs
            }
            for fut in tqdm(as_completed(futures), total=len(futures), desc="maps (grid x controller)", unit="map"):
                results[futures[fut]] = fut.result()
    wall = time.perf_counter() - t0
    record = {"airframes": args.airframes, "cells": args.cells, "duration_s": args.duration, "seed": args.seed}
    backend = "ray" if args.address or args.backend == "ray" else "processes"
    record.update({"wall_s": round(wall, 1), "workers": args.workers, "backend": backend, "grids": {}})
    for g in args.grids:
        ax_x, ax_y = GRIDS[g]
        maps = {c: cell_maps(results[(g, c)], args.cells) for c in args.controllers}
        plot(g, maps, args.out / f"robustness_{g}.png")
        record["grids"][g] = {
            "x": {"name": ax_x.name, "label": ax_x.label, "range": [ax_x.low, ax_x.high]},
            "y": {"name": ax_y.name, "label": ax_y.label, "range": [ax_y.low, ax_y.high]},
            "png": f"robustness_{g}.png",
            "controllers": {
                c: {
                    "crash_rate": float(np.mean(results[(g, c)]["crashed"])),
                    "median_rms_m": float(
                        np.nanmedian(np.where(results[(g, c)]["crashed"], np.nan, results[(g, c)]["rms_m"]))
                    )
                    if not all(results[(g, c)]["crashed"])
                    else None,
                    "crash_rate_map": _nan_none(maps[c][0]),
                    "rms_map_m": _nan_none(maps[c][1]),
                    "wall_s": round(results[(g, c)]["wall_s"], 1),
                }
                for c in args.controllers
            },
        }
    (args.out / "robustness.json").write_text(json.dumps(record, indent=1))
    print(
        f"{len(jobs)} maps x {args.airframes} airframes in {wall:.0f} s on {args.workers} workers ({os.cpu_count()} cores)"
    )
    for g, rec in record["grids"].items():
        for c, r in rec["controllers"].items():
            rms = "n/a" if r["median_rms_m"] is None else f"{1e3 * r['median_rms_m']:.1f} mm"
            print(f"  {g:13s} {c:12s} crash rate {r['crash_rate']:6.1%}   median RMS {rms}   ({r['wall_s']} s)")


def _none_nan(rows: list) -> np.ndarray:
    return np.array([[np.nan if v is None else v for v in row] for row in rows], dtype=float)


def _nan_none(a: np.ndarray) -> list:
    return [[None if not math.isfinite(v) else round(float(v), 6) for v in row] for row in a]


if __name__ == "__main__":
    main()
