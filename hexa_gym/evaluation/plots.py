"""Figures after the paper's Figs. 4-11, drawn from the run logs (matplotlib, Agg canvas).

Figures are built with ``matplotlib.figure.Figure`` on an Agg canvas, never through pyplot, so
drawing them changes no global backend (a notebook keeps its inline plots).

Each function takes the results folder and writes one PNG under ``<out>/figures/``; a figure whose
logs are missing (the scenario was not run) is skipped. :func:`make_figures` draws all of them and
returns the paths written.

=============================  ==============================================================
file                           content (seed 0)
=============================  ==============================================================
``fig4_tracking_error.png``    position-error norm, ``paper_tracking``, every policy (Fig. 4)
``fig5_tracking_path.png``     desired vs flown path, flyable and f_t = 0.5 Hz stress (Fig. 5)
``fig6_wind_shear.png``        states vs set points, SMESO estimate vs true disturbance (Fig. 6)
``fig7_wind_blow.png``         the same for the wind blow (Fig. 7)
``fig8_rotor_speeds_wind.png`` rotor speeds, wind shear and wind blow (Fig. 8)
``fig9_payload.png``           error norm and the z estimate vs the truth, payload (Fig. 9)
``fig10_payload_rotors.png``   rotor speeds, payload (Fig. 10)
``fig11_adrc_vs_smc.png``      error norms of every policy at (0, 0, 2) m, 10 deg yaw (Fig. 11)
``comparison_rms.png``         RMS position error, every scenario x policy
=============================  ==============================================================
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from hexa_gym.evaluation.metrics import (
    GRAVITY_M_S2,
    RunLog,
    estimated_force,
    position_error,
    state_error_norm,
    true_total_force,
)

MAIN_POLICY = "adrc"
POLICY_COLORS = {"adrc": "C0", "adrc_paper_gains": "C4", "smc": "C3", "pd": "C2", "rl_residual": "C1"}
STATE_LABELS = ("x (m)", "y (m)", "z (m)", "phi (deg)", "theta (deg)", "psi (deg)")


def _log(out: Path, scenario: str, policy: str, seed: int = 0) -> RunLog | None:
    path = out / "logs" / f"{scenario}__{policy}__seed{seed}.npz"
    return RunLog.load(path) if path.is_file() else None


def _policies_with(out: Path, scenario: str, policies: list[str]) -> dict[str, RunLog]:
    logs = {p: _log(out, scenario, p) for p in policies}
    return {p: lg for p, lg in logs.items() if lg is not None and len(lg)}


def _figure(size: tuple[float, float]) -> Figure:
    return Figure(figsize=size)


def _save(fig: Any, out: Path, name: str) -> Path:
    path = out / "figures" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def _mark_crash(ax: Any, log: RunLog, color: str) -> None:
    if log.crashed and log.crash_time_s is not None:
        ax.axvline(log.crash_time_s, color=color, ls=":", lw=1)


def error_norms(out: Path, scenario: str, policies: list[str], name: str, title: str) -> Path | None:
    """Position-error norm (cm) of every policy on ``scenario`` (Figs. 4 and 11)."""
    logs = _policies_with(out, scenario, policies)
    if not logs:
        return None
    fig = _figure((8, 5.5))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for p, lg in logs.items():
        c = POLICY_COLORS.get(p)
        ax1.plot(lg.t, 100 * np.linalg.norm(position_error(lg), axis=1), color=c, lw=1, label=p)
        ax2.plot(lg.t, state_error_norm(lg), color=c, lw=1, label=p)
        _mark_crash(ax1, lg, c)
    ax1.set_ylabel("|p_d - p| (cm)")
    ax2.set_ylabel("|x~| (m, rad, m/s, rad/s; 12 states)")
    ax2.set_xlabel("time (s)")
    ax1.set_title(title)
    ax1.legend(fontsize=8, ncol=len(logs), loc="best")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return _save(fig, out, name)


def tracking_path(out: Path, scenarios: list[str]) -> Path | None:
    """Desired vs flown path of the flyable and the stress lemniscate (Fig. 5)."""
    cases = [(s, _log(out, s, MAIN_POLICY)) for s in scenarios]
    cases = [(s, lg) for s, lg in cases if lg is not None and len(lg)]
    if not cases:
        return None
    fig = _figure((5.5 * len(cases), 4.8))
    for i, (s, lg) in enumerate(cases):
        ax = fig.add_subplot(1, len(cases), i + 1, projection="3d")
        ax.plot(*lg.ref_pose[:, :3].T, "k--", lw=1, label="desired")
        ax.plot(*lg.x1[:, :3].T, color="C0", lw=1.2, label=f"{MAIN_POLICY}")
        end = " (crashed)" if lg.crashed else ""
        ax.set_title(f"{s}{end}", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.legend(fontsize=8)
    return _save(fig, out, "fig5_tracking_path.png")


def states_and_disturbance(out: Path, scenario: str, name: str) -> Path | None:
    """States vs set points (top) and the SMESO estimate vs the true disturbance (bottom) (Figs. 6-7)."""
    lg = _log(out, scenario, MAIN_POLICY)
    if lg is None or not len(lg):
        return None
    fig = _figure((11, 9))
    axes = fig.subplots(4, 3, sharex=True)
    for j in range(6):
        ax = axes[j // 3, j % 3]
        scale = 1.0 if j < 3 else 180.0 / np.pi
        ax.plot(lg.t, scale * lg.ref_pose[:, j], "k--", lw=1, label="set point")
        ax.plot(lg.t, scale * lg.x1[:, j], color="C0", lw=1, label="measured")
        ax.set_ylabel(STATE_LABELS[j])
    axes[0, 0].legend(fontsize=7)
    est, true = estimated_force(lg), true_total_force(lg)
    for j, lab in enumerate(("f_x", "f_y", "f_z")):
        ax = axes[2, j]
        ax.plot(lg.t, true[:, j], "k--", lw=1, label="true (ext. + weight)")
        ax.plot(lg.t, est[:, j], color="C1", lw=1, label="SMESO m x3_hat")
        ax.set_ylabel(f"{lab} (N)")
    axes[2, 0].legend(fontsize=7)
    for j, lab in enumerate(("phi", "theta", "psi")):
        ax = axes[3, j]
        ax.plot(lg.t, lg.estimate[:, 3 + j], color="C1", lw=1)
        ax.set_ylabel(f"x3_hat {lab} (rad/s^2)")
        ax.set_xlabel("time (s)")
    fig.suptitle(f"{scenario}, {MAIN_POLICY}: states (top), reconstructed disturbances (bottom)", fontsize=10)
    return _save(fig, out, name)


def rotor_speeds(out: Path, scenarios: list[str], name: str) -> Path | None:
    """Rotor speeds (rad/s) of the main policy on each scenario, side by side (Figs. 8 and 10)."""
    logs = [(s, _log(out, s, MAIN_POLICY)) for s in scenarios]
    logs = [(s, lg) for s, lg in logs if lg is not None and len(lg)]
    if not logs:
        return None
    fig = _figure((6 * len(logs), 3.6))
    axes = fig.subplots(1, len(logs), squeeze=False)
    for ax, (s, lg) in zip(axes[0], logs):
        for i in range(lg.rotor_speeds.shape[1]):
            ax.plot(lg.t, lg.rotor_speeds[:, i], lw=0.8, label=f"w{i + 1}")
        ax.axhline(lg.omega_max, color="k", ls=":", lw=1, label="omega_max")
        ax.set_title(s, fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("rotor speed (rad/s)")
    axes[0, 0].legend(fontsize=7, ncol=4)
    return _save(fig, out, name)


def payload(out: Path) -> Path | None:
    """Error norm (left) and the z estimate vs the truth (right) for the payload case (Fig. 9)."""
    lg = _log(out, "paper_payload", MAIN_POLICY)
    if lg is None or not len(lg):
        return None
    fig = _figure((11, 3.8))
    a1, a2 = fig.subplots(1, 2)
    a1.plot(lg.t, 100 * np.linalg.norm(position_error(lg), axis=1), color="C0", lw=1)
    a1.set_ylabel("|p_d - p| (cm)")
    a1.set_xlabel("time (s)")
    a1.set_title("error norm (observer in the loop after its switch-on)", fontsize=9)
    a2.plot(lg.t, true_total_force(lg)[:, 2], "k--", lw=1, label="true: f_z - m g")
    a2.plot(lg.t, estimated_force(lg)[:, 2], color="C1", lw=1, label="SMESO m x3_hat_z")
    a2.axhline(-lg.mass_nominal * GRAVITY_M_S2, color="grey", ls=":", lw=0.8)
    a2.set_ylabel("z disturbance (N)")
    a2.set_xlabel("time (s)")
    a2.legend(fontsize=8)
    return _save(fig, out, "fig9_payload.png")


def comparison_bars(out: Path, runs: list[dict[str, Any]], scenarios: list[str], policies: list[str]) -> Path | None:
    """RMS position error (log scale) of every scenario x policy; a cross marks a crash."""
    if not runs:
        return None
    fig = _figure((max(8, 1.1 * len(scenarios)), 4.2))
    ax = fig.subplots()
    width = 0.8 / max(len(policies), 1)
    for k, p in enumerate(policies):
        for i, s in enumerate(scenarios):
            sel = [r["metrics"] for r in runs if r["scenario"] == s and r["policy"] == p]
            if not sel:
                continue
            v = [m["rms_position_error_m"] for m in sel if m["rms_position_error_m"] is not None]
            x = i + (k - (len(policies) - 1) / 2) * width
            val = float(np.mean(v)) if v else np.nan
            ax.bar(x, val, width, color=POLICY_COLORS.get(p), label=p if i == 0 or s == scenarios[0] else None)
            if any(m["crashed"] for m in sel):
                ax.plot(x, val if np.isfinite(val) else 1e-3, "kx", ms=7)
    ax.set_yscale("log")
    ax.set_xticks(range(len(scenarios)))
    ax.set_xticklabels(scenarios, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("RMS position error (m)")
    ax.set_title("RMS position error per scenario (mean over seeds; x = crashed or diverged)", fontsize=9)
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=8, ncol=len(uniq))
    return _save(fig, out, "comparison_rms.png")


def make_figures(out: str | Path, runs: list[dict[str, Any]], scenarios: list[str], policies: list[str]) -> list[Path]:
    """Draw every figure whose logs exist; returns the paths written."""
    out = Path(out)
    ran = set(scenarios)

    def has(*names: str) -> bool:  # never draw from stale logs of scenarios not in this sweep
        return any(n in ran for n in names)

    made = [
        error_norms(out, "paper_tracking", policies, "fig4_tracking_error.png",
                    "paper_tracking: error norms (flyable lemniscate)") if has("paper_tracking") else None,
        tracking_path(out, [s for s in ("paper_tracking", "paper_tracking_stress") if s in ran]),
        states_and_disturbance(out, "paper_wind_shear", "fig6_wind_shear.png") if has("paper_wind_shear") else None,
        states_and_disturbance(out, "paper_wind_blow", "fig7_wind_blow.png") if has("paper_wind_blow") else None,
        rotor_speeds(out, [s for s in ("paper_wind_shear", "paper_wind_blow") if s in ran], "fig8_rotor_speeds_wind.png"),
        payload(out) if has("paper_payload") else None,
        rotor_speeds(out, [s for s in ("paper_payload",) if s in ran], "fig10_payload_rotors.png"),
        error_norms(out, "paper_smc_comparison", policies, "fig11_adrc_vs_smc.png",
                    "paper_smc_comparison: (0, 0, 2) m with 10 deg yaw") if has("paper_smc_comparison") else None,
        comparison_bars(out, runs, scenarios, policies),
    ]  # fmt: skip
    return [p for p in made if p is not None]
