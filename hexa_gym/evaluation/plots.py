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

The policies drawn are those of the run (the ``policies`` given to :func:`make_figures`); the single-policy
figures show :func:`main_policy` of them (``adrc`` when it ran). Each policy keeps one colour in every figure
(:func:`policy_color`), and each figure carries its caption (:func:`caption`) under the plot and in the PNG's
``Description`` metadata, so it says what it shows and which policy wherever it is shown.
"""

from __future__ import annotations

import hashlib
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
"""The policy of the single-policy figures when it is in the run (else the run's first, :func:`main_policy`)."""
POLICY_COLORS = {
    "adrc": "#1f77b4",
    "adrc_paper_gains": "#9467bd",
    "smc": "#d62728",
    "pd": "#2ca02c",
    "rl_residual": "#ff7f0e",
}
"""The built-in policies' colours (matplotlib's C0, C4, C3, C2, C1), kept in every figure."""
OTHER_COLORS = ("#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#637939", "#e7ba52")
"""A qualitative palette without the built-ins' colours, for every other policy name (:func:`policy_color`)."""
ERROR_FLOOR_CM = 1e-4
"""Lowest error shown on the log-scale error plots, cm (1 um): an exact zero has no place on a log axis."""


def policy_color(name: str) -> str:
    """The colour of policy ``name`` in every figure: a built-in's own (:data:`POLICY_COLORS`), any other name's
    picked from :data:`OTHER_COLORS` by a hash of the name, so it is the same in every figure, run and process.

    >>> policy_color("adrc"), policy_color("mypd") == policy_color("mypd"), policy_color("mypd") in OTHER_COLORS
    ('#1f77b4', True, True)
    """
    if name in POLICY_COLORS:
        return POLICY_COLORS[name]
    digest = hashlib.sha256(name.encode("utf-8")).digest()
    return OTHER_COLORS[int.from_bytes(digest[:8], "big") % len(OTHER_COLORS)]


def main_policy(policies: list[str]) -> str:
    """The policy that the single-policy figures show: :data:`MAIN_POLICY` if it ran, else the first of the run."""
    return MAIN_POLICY if MAIN_POLICY in policies or not policies else policies[0]


CAPTIONS = {
    "fig4_tracking_error.png": "Position-error norm (top, cm, log scale) and 12-state error norm (bottom) of every "
    "policy of the run ({policies}) on paper_tracking, the flyable lemniscate; seed 0; errors below 1 um are "
    "drawn at 1 um (the paper's Fig. 4).",
    "fig5_tracking_path.png": "Desired (dashed) and flown path of {policy} on the flyable lemniscate and on the "
    "0.5 Hz stress case; seed 0 (Fig. 5).",
    "fig6_wind_shear.png": "{policy} under the eq. 41 wind shear (paper_wind_shear, seed 0): states against set "
    "points, the observer's force estimate against the true disturbance plus weight, and its attitude "
    "estimates. Shaded: when the wind blows (31-45 s at the paper's timings) (Fig. 6).",
    "fig7_wind_blow.png": "{policy} under the eq. 42 wind blow (paper_wind_blow, seed 0): states, force and "
    "attitude estimates as in Fig. 6. Shaded: when the wind blows (Fig. 7).",
    "fig8_rotor_speeds_wind.png": "Rotor speeds of {policy} under the wind shear and the wind blow, with the "
    "rotor limit (dotted); seed 0. Shaded: when the wind blows (Fig. 8).",
    "fig9_payload.png": "{policy} in paper_payload (seed 0). Left: position-error norm; until the observer is "
    "switched on (dashed line, 10 s at the paper's timings) nothing compensates gravity, hence the offset. "
    "Right: the observer's z force estimate against the truth. Shaded: the -5 N load (Fig. 9).",
    "fig10_payload_rotors.png": "Rotor speeds of {policy} in paper_payload, with the rotor limit (dotted); seed 0. "
    "Shaded: the load (Fig. 10).",
    "fig11_adrc_vs_smc.png": "Position-error norm (top, cm) and 12-state error norm (bottom), log scale, of every "
    "policy of the run ({policies}) holding (0, 0, 2) m with a 10 deg yaw set point (paper_smc_comparison, "
    "seed 0); errors below 1 um are drawn at 1 um (Fig. 11).",
    "comparison_rms.png": "RMS position error (log scale, mean over seeds) of every policy of the run "
    "({policies}) in every scenario; a cross marks a crash or a divergence.",
}
"""Each figure's caption; ``{policy}`` is the single-policy figures' policy, ``{policies}`` the run's."""


def caption(name: str, policies: list[str]) -> str:
    """The caption of figure ``name`` (a file name of :data:`CAPTIONS`) for a run of ``policies``."""
    return CAPTIONS[name].format(policy=main_policy(policies), policies=", ".join(policies))


STATE_LABELS = ("x (m)", "y (m)", "z (m)", "phi (deg)", "theta (deg)", "psi (deg)")


def _log(out: Path, scenario: str, policy: str, seed: int = 0) -> RunLog | None:
    path = out / "logs" / f"{scenario}__{policy}__seed{seed}.npz"
    return RunLog.load(path) if path.is_file() else None


def _policies_with(out: Path, scenario: str, policies: list[str]) -> dict[str, RunLog]:
    logs = {p: _log(out, scenario, p) for p in policies}
    return {p: lg for p, lg in logs.items() if lg is not None and len(lg)}


def _figure(size: tuple[float, float]) -> Figure:
    return Figure(figsize=size)


def _save(fig: Any, out: Path, name: str, policies: list[str]) -> Path:
    """Write ``fig`` as ``out/figures/name`` with its caption under the plot and in the PNG's metadata."""
    import textwrap

    path = out / "figures" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    text = caption(name, policies)
    width_in = fig.get_size_inches()[0]
    lines = textwrap.wrap(text, width=max(40, int(width_in * 15)))
    fig.tight_layout(rect=(0, 0.035 * len(lines) * 4.8 / fig.get_size_inches()[1], 1, 1))
    fig.text(0.01, 0.005, "\n".join(lines), fontsize=8, ha="left", va="bottom", color="#333333")
    fig.savefig(path, dpi=110, metadata={"Description": text})
    return path


def _shade_disturbance(ax: Any, log: RunLog) -> None:
    """Shade the span of ``log`` in which an external force or torque acts (the wind, the load)."""
    active = (np.linalg.norm(log.force_world, axis=1) > 1e-9) | (np.linalg.norm(log.torque_body, axis=1) > 1e-12)
    if np.any(active):
        idx = np.flatnonzero(active)
        ax.axvspan(log.t[idx[0]], log.t[idx[-1]], color="#fdd49e", alpha=0.45, lw=0, zorder=0)


def _observer_on_s(runs: list[dict[str, Any]], scenario: str, policy: str) -> float | None:
    """When ``policy``'s observer joined the loop in ``scenario`` (s, from the run's config), else None."""
    for r in runs:
        if r.get("scenario") == scenario and r.get("policy") == policy and r.get("seed", 0) == 0:
            observer = ((r.get("config") or {}).get("policy") or {}).get("observer") or {}
            on = observer.get("on_after_s")
            return float(on) if on else None
    return None


def _mark_crash(ax: Any, log: RunLog, color: str) -> None:
    if log.crashed and log.crash_time_s is not None:
        ax.axvline(log.crash_time_s, color=color, ls=":", lw=1)


def error_norms(out: Path, scenario: str, policies: list[str], name: str, title: str) -> Path | None:
    """Position-error norm (cm) and state-error norm of every policy on ``scenario``, log scale (Figs. 4, 11).

    On a log scale a policy whose error is 100 times smaller than another's stays readable (on a linear one
    every line but the largest sits on zero); errors below :data:`ERROR_FLOOR_CM` are drawn at it.
    """
    logs = _policies_with(out, scenario, policies)
    if not logs:
        return None
    fig = _figure((8, 6))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for p, lg in logs.items():
        c = policy_color(p)
        ax1.plot(lg.t, np.maximum(100 * np.linalg.norm(position_error(lg), axis=1), ERROR_FLOOR_CM), color=c, lw=1,
                 label=p)  # fmt: skip
        ax2.plot(lg.t, np.maximum(state_error_norm(lg), ERROR_FLOOR_CM / 100), color=c, lw=1, label=p)
        _mark_crash(ax1, lg, c)
    for ax in (ax1, ax2):
        ax.set_yscale("log")
    ax1.set_ylabel("|p_d - p| (cm, log)")
    ax2.set_ylabel("|x~| (m, rad, m/s, rad/s; 12 states, log)")
    ax2.set_xlabel("time (s)")
    ax1.set_title(title)
    ax1.legend(fontsize=8, ncol=len(logs), loc="best")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return _save(fig, out, name, list(policies))


def tracking_path(out: Path, scenarios: list[str], policies: list[str]) -> Path | None:
    """Desired vs flown path of the flyable and the stress lemniscate (Fig. 5), :func:`main_policy`'s."""
    main = main_policy(policies)
    cases = [(s, _log(out, s, main)) for s in scenarios]
    cases = [(s, lg) for s, lg in cases if lg is not None and len(lg)]
    if not cases:
        return None
    fig = _figure((5.5 * len(cases), 4.8))
    for i, (s, lg) in enumerate(cases):
        ax = fig.add_subplot(1, len(cases), i + 1, projection="3d")
        ax.plot(*lg.ref_pose[:, :3].T, "k--", lw=1, label="desired")
        ax.plot(*lg.x1[:, :3].T, color=policy_color(main), lw=1.2, label=main)
        end = " (crashed)" if lg.crashed else ""
        ax.set_title(f"{s}{end}", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.legend(fontsize=8)
    return _save(fig, out, "fig5_tracking_path.png", policies)


def states_and_disturbance(out: Path, scenario: str, name: str, policies: list[str]) -> Path | None:
    """States vs set points (top) and the observer's estimate vs the true disturbance (bottom) (Figs. 6-7), of
    :func:`main_policy`; the span in which the disturbance acts is shaded."""
    main = main_policy(policies)
    color = policy_color(main)
    lg = _log(out, scenario, main)
    if lg is None or not len(lg):
        return None
    fig = _figure((11, 9))
    axes = fig.subplots(4, 3, sharex=True)
    for j in range(6):
        ax = axes[j // 3, j % 3]
        scale = 1.0 if j < 3 else 180.0 / np.pi
        ax.plot(lg.t, scale * lg.ref_pose[:, j], "k--", lw=1, label="set point")
        ax.plot(lg.t, scale * lg.x1[:, j], color=color, lw=1, label=f"measured ({main})")
        ax.set_ylabel(STATE_LABELS[j])
    axes[0, 0].legend(fontsize=7)
    est, true = estimated_force(lg), true_total_force(lg)
    for j, lab in enumerate(("f_x", "f_y", "f_z")):
        ax = axes[2, j]
        ax.plot(lg.t, true[:, j], "k--", lw=1, label="true (ext. + weight)")
        ax.plot(lg.t, est[:, j], color="C1", lw=1, label="observer m x3_hat")
        ax.set_ylabel(f"{lab} (N)")
    axes[2, 0].legend(fontsize=7)
    for j, lab in enumerate(("phi", "theta", "psi")):
        ax = axes[3, j]
        ax.plot(lg.t, lg.estimate[:, 3 + j], color="C1", lw=1)
        ax.set_ylabel(f"x3_hat {lab} (rad/s^2)")
        ax.set_xlabel("time (s)")
    for ax in axes.flat:
        _shade_disturbance(ax, lg)
    fig.suptitle(f"{scenario}, {main}: states (top), reconstructed disturbances (bottom)", fontsize=10)
    return _save(fig, out, name, policies)


def rotor_speeds(out: Path, scenarios: list[str], name: str, policies: list[str]) -> Path | None:
    """Rotor speeds (rad/s) of :func:`main_policy` on each scenario, side by side (Figs. 8 and 10)."""
    main = main_policy(policies)
    logs = [(s, _log(out, s, main)) for s in scenarios]
    logs = [(s, lg) for s, lg in logs if lg is not None and len(lg)]
    if not logs:
        return None
    fig = _figure((6 * len(logs), 3.6))
    axes = fig.subplots(1, len(logs), squeeze=False)
    for ax, (s, lg) in zip(axes[0], logs):
        for i in range(lg.rotor_speeds.shape[1]):
            ax.plot(lg.t, lg.rotor_speeds[:, i], lw=0.8, label=f"w{i + 1}")
        ax.axhline(lg.omega_max, color="k", ls=":", lw=1, label="omega_max")
        _shade_disturbance(ax, lg)
        ax.set_title(f"{s}, {main}", fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("rotor speed (rad/s)")
    axes[0, 0].legend(fontsize=7, ncol=4)
    return _save(fig, out, name, policies)


def payload(out: Path, runs: list[dict[str, Any]], policies: list[str]) -> Path | None:
    """Error norm (left) and the z estimate vs the truth (right) of :func:`main_policy` for the payload case
    (Fig. 9), with the observer's switch-on (from the run's config) marked and the load's window shaded."""
    main = main_policy(policies)
    lg = _log(out, "paper_payload", main)
    if lg is None or not len(lg):
        return None
    on_s = _observer_on_s(runs, "paper_payload", main)
    fig = _figure((11, 4.2))
    a1, a2 = fig.subplots(1, 2)
    a1.plot(lg.t, 100 * np.linalg.norm(position_error(lg), axis=1), color=policy_color(main), lw=1, label=main)
    a1.set_ylabel("|p_d - p| (cm)")
    a1.set_xlabel("time (s)")
    a1.set_title(f"paper_payload, {main}: position-error norm", fontsize=9)
    a2.plot(lg.t, true_total_force(lg)[:, 2], "k--", lw=1, label="true: f_z - m g")
    a2.plot(lg.t, estimated_force(lg)[:, 2], color="C1", lw=1, label=f"{main}'s observer m x3_hat_z")
    a2.axhline(-lg.mass_nominal * GRAVITY_M_S2, color="grey", ls=":", lw=0.8)
    a2.set_title(f"paper_payload, {main}: z disturbance, estimate vs truth", fontsize=9)
    a2.set_ylabel("z disturbance (N)")
    a2.set_xlabel("time (s)")
    for ax in (a1, a2):
        _shade_disturbance(ax, lg)
        if on_s is not None:
            ax.axvline(on_s, color="k", ls="--", lw=1, label=f"observer on ({on_s:g} s)")
    a1.legend(fontsize=8)
    a2.legend(fontsize=8)
    return _save(fig, out, "fig9_payload.png", policies)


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
            ax.bar(x, val, width, color=policy_color(p))
            if any(m["crashed"] for m in sel):
                ax.plot(x, val if np.isfinite(val) else 1e-3, "kx", ms=7)
    ax.set_yscale("log")
    ax.set_xticks(range(len(scenarios)))
    ax.set_xticklabels(scenarios, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("RMS position error (m)")
    ax.set_title("RMS position error per scenario (mean over seeds; x = crashed or diverged)", fontsize=9)
    from matplotlib.patches import Patch

    handles = [Patch(color=policy_color(p), label=p) for p in policies]  # one entry per policy of the run
    ax.legend(handles=handles, fontsize=8, ncol=min(len(handles), 6))
    return _save(fig, out, "comparison_rms.png", policies)


def make_figures(out: str | Path, runs: list[dict[str, Any]], scenarios: list[str], policies: list[str]) -> list[Path]:
    """Draw every figure whose logs exist, for the ``policies`` of the run (in that order); returns the paths
    written."""
    out = Path(out)
    ran = set(scenarios)
    policies = list(policies)

    def has(*names: str) -> bool:  # never draw from stale logs of scenarios not in this sweep
        return any(n in ran for n in names)

    made = [
        error_norms(out, "paper_tracking", policies, "fig4_tracking_error.png",
                    "paper_tracking: error norms (flyable lemniscate)") if has("paper_tracking") else None,
        tracking_path(out, [s for s in ("paper_tracking", "paper_tracking_stress") if s in ran], policies),
        states_and_disturbance(out, "paper_wind_shear", "fig6_wind_shear.png", policies)
        if has("paper_wind_shear") else None,
        states_and_disturbance(out, "paper_wind_blow", "fig7_wind_blow.png", policies)
        if has("paper_wind_blow") else None,
        rotor_speeds(out, [s for s in ("paper_wind_shear", "paper_wind_blow") if s in ran],
                     "fig8_rotor_speeds_wind.png", policies),
        payload(out, runs, policies) if has("paper_payload") else None,
        rotor_speeds(out, [s for s in ("paper_payload",) if s in ran], "fig10_payload_rotors.png", policies),
        error_norms(out, "paper_smc_comparison", policies, "fig11_adrc_vs_smc.png",
                    "paper_smc_comparison: (0, 0, 2) m with 10 deg yaw") if has("paper_smc_comparison") else None,
        comparison_bars(out, runs, scenarios, policies),
    ]  # fmt: skip
    return [p for p in made if p is not None]
