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
