"""Training curves: the moving-average return from SB3's monitor file, and the curves' figure.

:func:`plot_training_curves` draws, from a training record (:func:`hexa_gym.rl.training.train`), the training
return and the validation return and RMS position error against RL steps and against wall time, with the shipped
(selected) model marked.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def monitor_episodes(monitor_csv: Path) -> np.ndarray:
    """The episodes of an SB3 monitor file as rows (return, length in RL steps, wall time s), shape (n, 3)."""
    if not Path(monitor_csv).is_file():
        return np.zeros((0, 3))
    data = np.genfromtxt(monitor_csv, delimiter=",", skip_header=2, ndmin=2)
    return data[:, :3] if data.size else np.zeros((0, 3))


def training_curve(monitor_csv: Path, window: int = 20) -> list[tuple[int, float]]:
    """(cumulative RL steps, moving-average episode return) pairs from an SB3 monitor file."""
    return [(int(s), float(r)) for s, r, _ in _smoothed(monitor_episodes(monitor_csv), window)]


def _smoothed(episodes: np.ndarray, window: int) -> list[tuple[float, float, float]]:
    """(cumulative RL steps, moving-average return, wall time s) of the monitor's episodes."""
    if len(episodes) == 0:
        return []
    returns, lengths, wall = episodes[:, 0], episodes[:, 1], episodes[:, 2]
    steps = np.cumsum(lengths)
    k = min(window, len(returns))
    smooth = np.convolve(returns, np.ones(k) / k, mode="valid")
    return list(zip(steps[k - 1 :].tolist(), smooth.tolist(), wall[k - 1 :].tolist()))


def plot_training_curves(
    monitor_csv: Path, png: Path, record: dict[str, Any], title: str | None = None, star_label: str = "shipped"
) -> Path | None:
    """Save a 2 x 2 figure: return (training episodes, moving average of 20; validation mean) and validation RMS
    position error, against RL steps (left) and wall time (right); the selected model (``record["selected_step"]``)
    as a red star labelled ``star_label``. ``None`` (nothing written) when the monitor file holds no episode."""
    curve = _smoothed(monitor_episodes(monitor_csv), 20)
    if not curve:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, ret, wall = (np.array(c) for c in zip(*curve))
    val = record.get("validation") or []
    selected = record.get("selected_step")
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex="col")
    for col, (xkey, xlabel) in enumerate((("timesteps", "RL steps (50 Hz decisions)"), ("wall_s", "wall time (s)"))):
        top, bottom = axes[0, col], axes[1, col]
        top.plot(steps if col == 0 else wall, ret, lw=1, label="training episodes (moving average of 20)")
        if val and all(xkey in v for v in val):
            vx = [v[xkey] for v in val]
            top.plot(vx, [v["mean_return"] for v in val], "o-", ms=3, label="validation (mean)")
            if all("rms_position_error_m" in v for v in val):
                bottom.plot(vx, [100 * v["rms_position_error_m"] for v in val], "o-", ms=3, color="C1")
            for v in val:
                if v["timesteps"] == selected:
                    top.plot([v[xkey]], [v["mean_return"]], "r*", ms=12, label=star_label)
                    if "rms_position_error_m" in v:
                        bottom.plot([v[xkey]], [100 * v["rms_position_error_m"]], "r*", ms=12)
        top.set_ylabel("episode return")
        bottom.set_ylabel("validation RMS position error (cm)")
        bottom.set_xlabel(xlabel)
        if any("rms_position_error_m" in v for v in val):
            bottom.set_yscale("log")
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
        top.legend(fontsize=7, loc="lower right")
    kind = record.get("kind", "residual")
    default = (
        "End-to-end PPO policy"
        if kind == "end_to_end"
        else f"Residual PPO on a {record.get('base', 'pd').upper()} base"
    )
    n = record.get("validation_episodes")
    fig.suptitle(
        f"{title or default}: {record.get('timesteps')} RL steps in {record.get('train_wall_s')} s"
        + (f", validation on {n} episodes" if n else "")
    )
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return Path(png)
