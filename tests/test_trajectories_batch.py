"""Batched reference sampling: ``sample_many`` and :class:`TrajectoryBatch` give the references of ``sample(t)``."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.task.trajectories import (
    Hover,
    Lemniscate,
    Piecewise,
    Reference,
    SetPoint,
    TrajectoryBatch,
    YawSetPoint,
    sample_times,
)

TASKS = {
    "hover": Hover((1.0, -2.0, 3.0, 0.0, 0.0, 0.3)),
    "setpoint-blend": SetPoint(
        (1.0, 1.0, 2.0, 0.0, 0.0, 1.0), start=(0.0, 0.0, 0.1, 0.0, 0.0, -3.0), duration=3.0, t0=1.0
    ),
    "setpoint-goal": SetPoint((1.0, 2.0, 3.0)),
    "setpoint-step": SetPoint((1.0, 2.0, 3.0), start=(0.0, 0.0, 1.0), duration=0.0, t0=2.0),
    "yaw-setpoint": YawSetPoint(start=(0.0, 0.0, 0.1), duration=4.0, t0=0.5),
    "lemniscate-paper": Lemniscate(),
    "lemniscate-ramped": Lemniscate(a=1.4, b=0.2, f_t=0.08, origin=(1.0, -1.0, 1.0), t0=2.0, duration=15.0, ramp=3.0),
    "lemniscate-endless-ramp": Lemniscate(a=2.0, b=0.0, f_t=0.2, ramp=1.0, yaw=0.4),
    "lemniscate-no-ramp-ended": Lemniscate(duration=5.0),
}

# every case boundary of the blends and warps, and a dense sweep in between (negative times included)
TIMES = np.concatenate([np.linspace(-1.0, 25.0, 1301), [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 4.5, 5.0, 14.0, 15.0, 17.0]])


def _stacked(task, times) -> np.ndarray:
    refs = [task.sample(float(t)) for t in times]
    return np.array([np.concatenate([r.pose, r.velocity, r.acceleration]) for r in refs])


@pytest.mark.parametrize("name", TASKS)
def test_sample_many_is_sample_at_each_time(name: str) -> None:
    task = TASKS[name]
    # the same arithmetic in array form: equal to a few ulps of the largest entry (sin/cos of numpy's array loops)
    assert_allclose(task.sample_many(TIMES), _stacked(task, TIMES), rtol=0, atol=1e-12)


def test_batch_samples_each_vehicle_at_its_own_time() -> None:
    tasks = list(TASKS.values()) * 3
    rng = np.random.default_rng(0)
    t = rng.uniform(-0.5, 20.0, len(tasks))
    batch = TrajectoryBatch(tasks)
    expected = np.array([_stacked(task, [ti])[0] for task, ti in zip(tasks, t)])
    assert_allclose(batch.sample(t), expected, rtol=0, atol=1e-12)
    ids = np.array([4, 0, 11])  # a subset, in any order
    assert_allclose(batch.sample(t[ids], ids), expected[ids], rtol=0, atol=1e-12)


def test_batch_follows_new_tasks_and_other_kinds() -> None:
    class Circle:  # a user's task: only sample(t)
        def sample(self, t: float) -> Reference:
            return Reference(np.array([np.cos(t), np.sin(t), 1.0, 0.0, 0.0, 0.0]))

    class SlowLemniscate(Lemniscate):  # overrides sample: must not be sampled by Lemniscate's rows
        def sample(self, t: float) -> Reference:
            return super().sample(0.5 * t)

    batch = TrajectoryBatch([Hover(), Hover()])
    batch.set(0, Circle())
    batch.set(1, SlowLemniscate(ramp=1.0))
    t = np.array([0.7, 3.0])
    assert_allclose(batch.sample(t)[0, :3], [np.cos(0.7), np.sin(0.7), 1.0], atol=1e-15)
    assert_allclose(batch.sample(t)[1], _stacked(Lemniscate(ramp=1.0), [1.5])[0], atol=1e-12)
    pw = Piecewise([(0.0, TASKS["setpoint-blend"]), (5.0, TASKS["lemniscate-ramped"]), (9.0, Circle())])
    assert_allclose(pw.sample_many(TIMES), _stacked(pw, TIMES), rtol=0, atol=1e-12)
    assert_allclose(sample_times(Circle(), [0.1, 0.2]), _stacked(Circle(), [0.1, 0.2]))


def test_batch_rejects_mismatched_times() -> None:
    batch = TrajectoryBatch([Hover(), Hover()])
    with pytest.raises(ValueError, match="one time per vehicle"):
        batch.sample([0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        batch.sample([0.0, np.nan])


def test_per_vehicle_task_env_references_are_each_tasks_sample():
    from hexa_gym.rl.domain import draw_training_task
    from hexa_gym.task.observation import REF_POSE
    from hexa_gym.vector.tasks import PerVehicleTaskVectorEnv

    env = PerVehicleTaskVectorEnv(12, draw_training_task, duration=8.0, engine="numpy")
    obs, _ = env.reset(seed=4)
    speeds = np.full((12, 6), 600.0)
    for _ in range(40):
        obs, *_ = env.step(speeds)
    t = env.sim_time
    expected = np.array([_stacked(task, [ti])[0] for task, ti in zip(env.tasks, t)])
    # the batched call gives what each vehicle's own task.sample(t) gives (vehicles that crashed restarted at t = 0)
    assert_allclose(obs[:, REF_POSE.start :], expected, rtol=0, atol=1e-12)
    assert len({type(task).__name__ for task in env.tasks}) >= 2  # several kinds sampled in one step
    env.close()
