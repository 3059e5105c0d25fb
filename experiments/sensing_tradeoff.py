"""The observer-bandwidth trade-off under sensor noise: predicted RMS against eps, with simulated points.

Usage::

    python experiments/sensing_tradeoff.py [--out results] [--duration 12] [--seeds 2]

For the ``"rotors"`` sensing preset scaled by 0.5, 1 and 2, the script draws the position-error
RMS that :mod:`hexa_gym.controllers.noise` predicts from the noise alone (solid), the tuning
criterion ``sqrt(noise RMS^2 + peak after a 0.5 N step^2)`` (dashed) and the eps that
:meth:`ADRCPolicy.for_sensing` picks (star), against eps. On top, the RMS measured in the env
(ADRC + SMESO hovering at (0, 0, 2) m under ``SensorNoise`` with that model; circles, mean over
seeds), and below, the predicted rotor-thrust noise against the admissible bound. It extends the
paper's own eps study to noisy measurements. Writes ``figures/eps_tradeoff.png`` and
``eps_tradeoff.json`` under ``--out``; prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

import hexa_gym  # noqa: F401
from hexa_gym.controllers import ADRCPolicy, ObserverGains
from hexa_gym.controllers.tuning import THRUST_SIGMAS, choose_eps
from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.trajectories import Hover
from hexa_gym.wrappers import SensorNoise

SCALES = (0.5, 1.0, 2.0)
SIM_EPS = (0.03, 0.045, 0.065, 0.1, 0.16)


def scaled(scale: float) -> SensingModel:
    base = SensingModel.preset("rotors")
    return base.replace(std_x1=base.std_x1 * scale, std_x2=base.std_x2 * scale)


def simulate(model: SensingModel, eps: float, seed: int, duration: float, settle_s: float = 2.0) -> dict[str, float]:
    env = SensorNoise(
        gym.make("TiltedHexarotor-v0", task=Hover((0.0, 0.0, 2.0)), duration=duration, initial_state="air"),
        model=model,
    )
    policy = ADRCPolicy.from_env(env, observer_gains=ObserverGains(eps=eps))
    obs, _ = env.reset(seed=seed)
    base = env.unwrapped
    errors, saturated, start, done = [], [], True, False
    while not done:
        action, _ = policy.predict(obs, episode_start=start)
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        truth = base.true_state
        errors.append(np.asarray(truth.position) - np.array([0.0, 0.0, 2.0]))
        saturated.append(bool(info["saturated"].any()))
    env.close()
    e = np.array(errors)[int(settle_s / base.control_dt) :]
    return {"rms_m": float(np.sqrt(np.mean(np.sum(e**2, axis=1)))), "saturation": float(np.mean(saturated))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--duration", type=float, default=12.0, help="simulated s per point")
    parser.add_argument("--seeds", type=int, default=2, help="seeds per simulated point")
    args = parser.parse_args()
    params = HexarotorParams()
    curves, points = {}, []
    jobs = [(s, e, k) for s in SCALES for e in SIM_EPS for k in range(args.seeds)]
    sims: dict[tuple[float, float], list[dict[str, float]]] = {}
    for s, e, k in tqdm(jobs, desc="simulated points", unit="run"):
        sims.setdefault((s, e), []).append(simulate(scaled(s), e, k, args.duration))
    for s in SCALES:
        t = choose_eps(scaled(s), params=params)
        curves[s] = {
            "eps_s": [c.value for c in t.candidates],
            "noise_rms_m": [c.noise_rms_m for c in t.candidates],
            "total_m": [c.total_m for c in t.candidates],
            "thrust_std_n": [c.thrust_std_n for c in t.candidates],
            "chosen_eps_s": t.value,
        }
        for e in SIM_EPS:
            runs = sims[(s, e)]
            points.append({"scale": s, "eps_s": e, "rms_m": float(np.mean([r["rms_m"] for r in runs])),
                           "saturation": float(np.mean([r["saturation"] for r in runs]))})  # fmt: skip

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.4]})
    colors = dict(zip(SCALES, ("tab:green", "tab:blue", "tab:red")))
    for s, c in curves.items():
        col = colors[s]
        lab = f"rotors x {s:g} ({100 * 0.01 * s:.1f} cm, {0.017 * s:.3f} rad)"
        ax.plot(c["eps_s"], 100 * np.array(c["noise_rms_m"]), color=col, label=f"{lab}: predicted, noise")
        ax.plot(c["eps_s"], 100 * np.array(c["total_m"]), color=col, ls="--", lw=1)
        i = c["eps_s"].index(c["chosen_eps_s"])
        ax.plot(c["chosen_eps_s"], 100 * c["total_m"][i], marker="*", ms=13, color=col, ls="none")
        pts = [p for p in points if p["scale"] == s]
        ax.plot([p["eps_s"] for p in pts], [100 * p["rms_m"] for p in pts], "o", mfc="none", color=col, ms=7)
        ax2.plot(c["eps_s"], c["thrust_std_n"], color=col)
    ax.plot([], [], "k--", lw=1, label="predicted, noise + 0.5 N step peak (the criterion)")
    ax.plot([], [], "ko", mfc="none", label="simulated (env, ADRC + SMESO, hover)")
    ax.plot([], [], "k*", ms=10, ls="none", label="eps chosen by for_sensing")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylabel("3-D position error RMS (cm)")
    ax.set_title("Observer time scale eps under RotorS-like sensing noise", fontsize=10)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    ax2.axhline(params.hover_thrust / THRUST_SIGMAS, color="k", lw=1, ls=":")
    ax2.text(0.031, params.hover_thrust / THRUST_SIGMAS * 1.1, "hover thrust / 3 (admissible below)", fontsize=7)
    ax2.set_yscale("log")
    ax2.set_ylabel("rotor thrust\nnoise std (N)")
    ax2.set_xlabel("eps (s)")
    ax2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    (args.out / "figures").mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "figures" / "eps_tradeoff.png", dpi=110)
    doc = {"curves": {str(k): v for k, v in curves.items()}, "simulated": points, "duration_s": args.duration,
           "seeds": args.seeds}  # fmt: skip
    (args.out / "eps_tradeoff.json").write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps({"chosen_eps_s": {str(s): c["chosen_eps_s"] for s, c in curves.items()}, "simulated": points}))


if __name__ == "__main__":
    main()
