"""The Ray backend: one task per run, the same numbers as local processes (issue 13)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

pytest.importorskip("ray")

from hexa_gym.evaluation.cli import main  # noqa: E402
from hexa_gym.evaluation.metrics import RunLog  # noqa: E402
from hexa_gym.evaluation.ray_backend import ray_map, ray_session  # noqa: E402

SUBSET = ["--quick", "--scenarios", "paper_smc_comparison", "sensor_noise", "--policies", "adrc", "smc",
          "--seeds", "0", "1", "--no-progress"]  # fmt: skip
"""8 quick runs; sensor_noise draws its noise from the seed, so seeds matter."""


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray with 2 CPUs for the whole module (start-up costs seconds), shut down after it."""
    with ray_session(None, workers=2) as ray:
        assert ray.cluster_resources()["CPU"] == 2
        yield ray


def test_ray_and_processes_give_identical_outputs(local_ray, tmp_path):
    procs, rays = tmp_path / "processes", tmp_path / "ray"
    assert main([*SUBSET, "--workers", "2", "--out", str(procs)]) == 0
    assert main([*SUBSET, "--backend", "ray", "--out", str(rays)]) == 0
    a = json.loads((procs / "summary.json").read_text())
    b = json.loads((rays / "summary.json").read_text())
    assert len(a["runs"]) == 8
    assert a["runs"] == b["runs"]  # every metric, event and config, bit for bit
    assert (procs / "metrics.csv").read_text() == (rays / "metrics.csv").read_text()
    for run in a["runs"]:
        la, lb = RunLog.load(procs / run["log"]), RunLog.load(rays / run["log"])
        for name in RunLog._ARRAYS:
            np.testing.assert_array_equal(getattr(la, name), getattr(lb, name), err_msg=f"{run['log']}: {name}")
    assert json.loads((rays / "timing.json").read_text())["backend"] == "ray"


def test_a_task_whose_worker_dies_is_yielded_as_an_error(local_ray):
    def square_or_die(x):
        if x == 2:
            os._exit(1)  # the worker process dies: Ray retries, then gives up
        return x * x

    got = dict(ray_map(square_or_die, [1, 2, 3]))
    assert got[0] == 1 and got[2] == 9
    assert isinstance(got[1], local_ray.exceptions.RayError)


def test_tune_search_returns_a_loadable_best_checkpoint(local_ray, tmp_path):
    pytest.importorskip("stable_baselines3")
    from hexa_gym.rl import ResidualPolicy
    from hexa_gym.rl.tune import METRIC, tune_residual

    zip_path, record = tune_residual(
        out=tmp_path, num_samples=2, iterations=2, steps_per_iteration=128, val_episodes=1, cpus=2
    )
    policy = ResidualPolicy.load(zip_path)
    hp = record["tune"]
    np.testing.assert_allclose(policy.config.action_penalty, hp["action_penalty"])
    np.testing.assert_allclose(policy.config.scale[0], 3.0 * hp["residual_scale"])  # default force scale 3 N
    assert 1e-4 <= hp["learning_rate"] <= 1e-3 and 0.5 <= hp["residual_scale"] <= 1.5
    # the best is the lowest score any trial reported at any round, read back from Tune's own logs
    reported = [
        json.loads(line)[METRIC]
        for f in (tmp_path / "residual_tune").glob("*/result.json")
        for line in f.read_text().splitlines()
    ]
    assert hp["trials"] == 2 and 2 <= len(reported) <= 4
    assert hp[METRIC] == min(reported)
    obs = np.zeros(30)
    obs[2] = obs[14] = 1.0  # at z = 1 m with a z = 1 m reference (position 0:3, reference pose 12:18)
    action, _ = policy.predict(obs, deterministic=True)
    assert action.shape == (6,) and np.all(np.isfinite(action))


def test_train_residual_tune_flag_runs_the_search(tmp_path, monkeypatch, capsys):
    import importlib.util
    from pathlib import Path

    script = Path(__file__).parents[1] / "experiments" / "train_residual.py"
    spec = importlib.util.spec_from_file_location("train_residual_script", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    calls = []

    def fake_search(**kwargs):
        calls.append(kwargs)
        return tmp_path / "best" / "residual_ppo_smc.zip", {"tune": {"val_score_m": 0.1}}

    monkeypatch.setattr("hexa_gym.rl.tune.tune_residual", fake_search)
    module.main(["--tune", "3", "--base", "smc", "--seed", "7", "--out", str(tmp_path)])
    assert calls == [{"out": str(tmp_path), "num_samples": 3, "base_name": "smc", "seed": 7}]
    assert "residual_ppo_smc.zip" in capsys.readouterr().out
