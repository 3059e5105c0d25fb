"""The residual's training curve: the moving-average return from SB3's monitor file, and its plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def training_curve(monitor_csv: Path, window: int = 20) -> list[tuple[int, float]]:
    """(cumulative RL steps, moving-average episode return) pairs from an SB3 monitor file."""
    if not Path(monitor_csv).is_file():
        return []
    data = np.genfromtxt(monitor_csv, delimiter=",", skip_header=2, ndmin=2)
    if data.size == 0:
        return []
    returns, lengths = data[:, 0], data[:, 1]
    steps = np.cumsum(lengths)
    k = min(window, len(returns))
    smooth = np.convolve(returns, np.ones(k) / k, mode="valid")
    return [(int(s), float(r)) for s, r in zip(steps[k - 1 :], smooth)]


def plot_training_curve(
    monitor_csv: Path,
    png: Path,
    validation: list[dict[str, float]] | None = None,
    selected_step: int | None = None,
    validation_episodes: int | None = None,
) -> Path | None:
    """Save the moving-average training return (and the validation returns, each the mean over
    ``validation_episodes`` held-out episodes) against RL steps as a PNG."""
    curve = training_curve(monitor_csv)
    if not curve:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, ret = zip(*curve)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(steps, ret, label="training episodes (moving average of 20)")
    if validation:
        vx = [v["timesteps"] for v in validation]
        vy = [v["mean_return"] for v in validation]
        episodes = f"{validation_episodes} " if validation_episodes else ""
        ax.plot(vx, vy, "o-", ms=4, label=f"validation ({episodes}held-out episodes)")
        if selected_step is not None and selected_step in vx:
            i = vx.index(selected_step)
            ax.plot([vx[i]], [vy[i]], "r*", ms=12, label="shipped (best validation)")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_xlabel("RL steps (50 Hz decisions)")
    ax.set_ylabel("episode return")
    ax.set_title("Residual PPO on a PD base, domain-randomized tasks")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return png
