"""The sweep on the vector engine: the same runs, logs and metrics as on PyBullet; the engine table; its parts."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from hexa_gym.evaluation import engines, vector_batch, vector_plan, vector_sweep
from hexa_gym.evaluation import scenarios as scenario_table
from hexa_gym.evaluation.metrics import RunLog
from hexa_gym.evaluation.report import engines_section
from hexa_gym.evaluation.runner import Job, _timed
from hexa_gym.evaluation.scenario import Scenario, WrapperSpec, vector_twin
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.observation import REF_POSE
from hexa_gym.task.trajectories import Hover, Lemniscate, Reference, SetPoint, sample_times
from hexa_gym.vector import TiltedHexarotorVectorEnv
from hexa_gym.vector.tasks import REFERENCE_BLOCK, FixedTaskVectorEnv
from hexa_gym.wrappers import DrydenWind, MotorFault, SensorNoise, WindShear
from hexa_gym.wrappers.vector import VectorDrydenWind, VectorSubset, VectorWindShear

AIR_GUST = Scenario(
    name="test_air_gust",
    description="airborne hover at (1, 1, 2) m; Dryden turbulence, a rotor fault and an eq. 41 gust",
    task=Hover((1.0, 1.0, 2.0)),
    duration_s=1.0,
    initial_state="air",
    wrappers=(
        WrapperSpec(DrydenWind, {"w20": 7.7, "altitude": 2.0}),
        WrapperSpec(MotorFault, {"rotor": 2, "fraction": 0.3, "start": 0.4}),
        WrapperSpec(WindShear, {"amplitude": 0.5, "start": 0.2, "duration": 0.5, "period": 0.2}),
    ),
    seeds=(0, 1),
    events_s=(0.4,),
)
AIR_NOISE = Scenario(
    name="test_air_noise",
    description="airborne set-point change with Gaussian sensor noise",
    task=SetPoint((0.5, 0.0, 1.5, 0.0, 0.0, 0.0), start=(0.0, 0.0, 1.5, 0.0, 0.0, 0.0), duration=0.5),
    duration_s=0.8,
    initial_state="air",
    wrappers=(WrapperSpec(SensorNoise, {}),),
    seeds=(3,),
)


@pytest.fixture
def air_scenarios(monkeypatch: pytest.MonkeyPatch) -> None:
    """Two short airborne cases, known by name to ``get_scenario`` for the test."""
    for s in (AIR_GUST, AIR_NOISE):
        monkeypatch.setitem(scenario_table._BY_NAME, s.name, s)


def _jobs(tmp_path) -> list[Job]:
    gust = [Job(AIR_GUST.name, p, seed, 1.0, str(tmp_path)) for p in ("adrc", "pd") for seed in AIR_GUST.seeds]
    return [*gust, Job(AIR_NOISE.name, "pd", 3, 1.0, str(tmp_path))]


@pytest.mark.slow
def test_airborne_runs_match_pybullet(air_scenarios, tmp_path):
    """Airborne (no ground contact), the engines integrate the same model: the same logs and metrics to rounding,
    with each vehicle's own task, seed and wrappers, and the finished vehicles masked out (different lengths)."""
    jobs = _jobs(tmp_path)
    ticks: list[float] = []
    vector = vector_sweep.run_jobs(jobs, progress=ticks.append)
    assert ticks and ticks[-1] == pytest.approx(sum(j.cost() for j in jobs))
    assert ticks == sorted(ticks)
    for job, (entry, log, seconds) in zip(jobs, vector):
        ref_entry, ref_log, _ = _timed(job)
        assert "error" not in entry, entry.get("error")
        assert seconds >= 0.0
        assert len(log) == len(ref_log) == round(job.scenario_spec.duration_s * 250)
        for key in ("x1", "x2", "ref_pose", "action", "rotor_speeds", "force_world", "estimate"):
            assert_allclose(
                getattr(log, key), getattr(ref_log, key), rtol=1e-6, atol=1e-6, err_msg=f"{job.stem}: {key}"
            )
        assert_array_equal(log.saturated, ref_log.saturated)
        assert entry["config"] == ref_entry["config"]
        assert entry["log"] == ref_entry["log"]
        for k, v in ref_entry["metrics"].items():
            if isinstance(v, float):
                assert_allclose(entry["metrics"][k], v, rtol=1e-6, atol=1e-9, err_msg=f"{job.stem}: {k}")
            else:
                assert entry["metrics"][k] == v, (job.stem, k)
    gust_force = [log.force_world for _, log, _ in vector[:4]]
    assert np.abs(gust_force[0] - gust_force[1]).max() > 1e-3  # seeds 0 and 1 draw different turbulence


def test_ground_take_off_differs_only_by_contact(tmp_path):
    """A case that takes off from the ground: the engines' contact models differ (PyBullet's solver, the vector
    engine's rest rule), which leaves a trace far below the flight's own error."""
    job = Job("paper_smc_comparison", "pd", 0, 0.05, str(tmp_path))
    (entry, log, _), (ref_entry, ref_log, _) = vector_sweep.run_jobs([job])[0], _timed(job)
    assert len(log) == len(ref_log)
    m, r = entry["metrics"], ref_entry["metrics"]
    assert m["crashed"] == r["crashed"] is False
    assert_allclose(m["rms_position_error_m"], r["rms_position_error_m"], rtol=1e-2)
    # PyBullet's friction and penetration while the yawing body lifts off move it ~2 mm sideways at this time scale
    assert_allclose(log.x1[-1, :3], ref_log.x1[-1, :3], atol=5e-3)


def test_a_wrapper_without_twin_is_named_before_anything_runs(monkeypatch, tmp_path):
    def Blindfold(env):  # noqa: N802  (named like a wrapper class)
        return env

    odd = Scenario(name="test_blindfold", description="-", task=Hover(), duration_s=1.0,
                   wrappers=(WrapperSpec(Blindfold, {}),))  # fmt: skip
    monkeypatch.setitem(scenario_table._BY_NAME, odd.name, odd)
    with pytest.raises(ValueError, match=r"test_blindfold.*Blindfold has no vector twin"):
        vector_sweep.run_jobs([Job(odd.name, "pd", 0, 1.0, str(tmp_path))])
    assert vector_twin(DrydenWind) is VectorDrydenWind


def test_layers_merge_equal_wrappers_and_keep_each_stack_order():
    a = scenario_table.get_scenario("realistic_wind_shear")
    b = scenario_table.get_scenario("paper_wind_shear")
    c = scenario_table.get_scenario("combined")
    layers = vector_plan.plan_layers([a, b, c, a])
    by_source = [(layer.source, layer.vehicles) for layer in layers]
    assert ("WindShear", [0, 1, 3]) in by_source
    names = [s for s, _ in by_source]
    assert names.index("ModelMismatch") < names.index("DrydenWind") < names.index("MotorFault")
    noise = [v for s, v in by_source if s == "SensorNoise"]
    assert sorted(noise) == [[0, 3], [2]]  # the rotors preset and the defaults: two layers
    assert all(names.index("WindShear") < i for i, s in enumerate(names) if s == "SensorNoise")


def test_subset_disturbs_its_vehicles_as_the_wrapper_on_its_own_batch():
    """Dryden on vehicles 1 and 3 of four: they fly as a two-vehicle batch with the wrapper and their seeds;
    vehicles 0 and 2 as with no wrapper."""
    hover = np.full((4, 6), TiltedHexarotorVectorEnv(1).params.hover_speed)
    sub = VectorSubset(TiltedHexarotorVectorEnv(4), lambda e: VectorDrydenWind(e, w20=7.7), [1, 3])
    pair = VectorDrydenWind(TiltedHexarotorVectorEnv(2), w20=7.7)
    plain = TiltedHexarotorVectorEnv(4)
    o_sub, info = sub.reset(seed=[10, 11, 12, 13])
    pair.reset(seed=[11, 13])
    plain.reset(seed=[10, 11, 12, 13])
    for _ in range(40):
        o_sub, _, _, _, info = sub.step(hover)
        o_pair, *_ = pair.step(hover[:2])
        o_plain, *_ = plain.step(hover)
    assert_allclose(o_sub[[1, 3]], o_pair, rtol=0, atol=1e-12)
    assert_allclose(o_sub[[0, 2]], o_plain[[0, 2]], rtol=0, atol=1e-12)
    report = info["disturbance"]["sources"]["DrydenWind"]
    assert_array_equal(info["disturbance"]["_sources"], [False, True, False, True])
    assert np.all(report["force_world"][[0, 2]] == 0.0) and np.abs(report["force_world"][[1, 3]]).max() > 0


def test_two_subsets_of_one_wrapper_keep_their_own_wrench():
    env = TiltedHexarotorVectorEnv(3)
    env = VectorSubset(env, lambda e: VectorWindShear(e, amplitude=0.5, start=0.0), [0])
    env = VectorSubset(env, lambda e: VectorWindShear(e, amplitude=0.2, start=0.0), [2])
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.full((3, 6), 700.0))
    fx = info["external_force_world"][:, 0]
    assert_allclose(np.abs(fx), [0.5, 0.0, 0.2], atol=1e-12)
    assert_allclose(np.abs(info["disturbance"]["sources"]["WindShear"]["force_world"][:, 0]), [0.5, 0.0, 0.2])


def test_fixed_tasks_give_each_vehicle_its_own_start_and_reference():
    tasks = [Hover((0.0, 0.0, 1.0)), Hover((1.0, -1.0, 2.0)), Hover((0.0, 0.0, 1.0))]
    env = FixedTaskVectorEnv(tasks, ["air", "ground", "air"], duration=1.0)
    obs, _ = env.reset(seed=0)
    assert_allclose(obs[:, :3], [[0, 0, 1], [1, -1, 0.1], [0, 0, 1]], atol=1e-12)
    assert_allclose(obs[1, 12:15], [1, -1, 2])
    with pytest.raises(ValueError, match="vehicle 1: initial_state starts at"):
        FixedTaskVectorEnv([Hover(), Hover((0.0, 0.0, 500.0))], "air", duration=1.0)
    with pytest.raises(ValueError, match="initial_states must be one spec or a sequence of 2"):
        FixedTaskVectorEnv([Hover(), Hover()], ["air"], duration=1.0)


class _Circle:
    """A task of one's own (no batched kernel): a 1 m circle at 1 m height, NaN from ``bad_after`` s on."""

    def __init__(self, bad_after: float = float("inf")) -> None:
        self.bad_after = bad_after

    def sample(self, t: float) -> Reference:
        pose = np.array([np.cos(t), np.sin(t), 1.0, 0.0, 0.0, 0.0])
        if t > self.bad_after:
            pose[0] = np.nan
        return Reference(pose, np.array([-np.sin(t), np.cos(t), 0, 0, 0, 0.0]))


def test_fixed_task_references_are_each_vehicles_sample_at_its_own_step_across_blocks_and_restarts():
    """The references come in blocks of REFERENCE_BLOCK steps per task; every step, every vehicle's reference is
    its task's at its own time, also when an autoreset puts one vehicle of a task far behind the others."""
    lem = Lemniscate(origin=(0.0, 0.0, 1.0))
    tasks = [lem, lem, _Circle(), SetPoint((0.5, 0.0, 1.0))]
    env = FixedTaskVectorEnv(tasks, "air", duration=2.0, control_hz=250)
    obs, _ = env.reset(seed=0)
    hover = np.full((4, 6), HexarotorParams().hover_speed)
    for k in range(REFERENCE_BLOCK + 40):
        if k == 300:  # vehicle 1 restarts, 300 steps behind vehicle 0 on the same task
            env.reset(options={"reset_mask": np.array([False, True, False, False])})
            obs = env._obs.copy()
        t = env._state.steps * env.control_dt
        for i, task in enumerate(tasks):
            assert_array_equal(obs[i, REF_POSE.start :], sample_times(task, t[i : i + 1])[0])
        obs, *_ = env.step(hover)


def test_a_task_that_turns_non_finite_raises_at_that_step_not_when_its_block_is_sampled():
    env = FixedTaskVectorEnv([_Circle(bad_after=0.5), Hover()], "air", duration=2.0, control_hz=250)
    env.reset(seed=0)
    hover = np.full((2, 6), HexarotorParams().hover_speed)
    for _ in range(125):  # t = 0.004 ... 0.5 s: finite (the block already holds the NaN rows beyond)
        env.step(hover)
    with pytest.raises(ValueError, match=r"task.sample\(0.504\) returned a Reference with NaN or inf in pose\[0\]"):
        env.step(hover)


def _run(scenario, policy, seed, rms, crashed=False, sat=0.0):
    metrics = {"rms_position_error_m": rms, "max_position_error_m": 2 * rms, "saturation_fraction": sat,
               "recovery_time_s": None, "crashed": crashed, "crash_reason": "tilt" if crashed else None}  # fmt: skip
    return {"scenario": scenario, "policy": policy, "seed": seed, "metrics": metrics}


def test_engine_table_compares_the_same_runs_per_scenario(tmp_path):
    reference = [_run("a", "adrc", 0, 0.010), _run("a", "adrc", 1, 0.020), _run("b", "pd", 0, 0.5, crashed=True),
                 _run("only_in_reference", "pd", 0, 0.1)]  # fmt: skip
    (tmp_path / "summary.json").write_text(
        json.dumps({"runs": reference, "git": {"commit": "abc1234", "dirty": False}})
    )
    vector = [_run("a", "adrc", 0, 0.011), _run("a", "adrc", 1, 0.0203, sat=0.25), _run("b", "pd", 0, 0.5),
              _run("only_in_vector", "pd", 0, 0.1)]  # fmt: skip
    rows = {r["scenario"]: r for r in engines.engine_table(vector, tmp_path)}
    assert set(rows) == {"a", "b"}
    a, b = rows["a"], rows["b"]
    assert a["runs"] == 2 and a["crash_agree"] == 2 and a["worst"] == "adrc/0"
    assert_allclose(a["max_rms_diff_m"], 0.001, rtol=1e-9)
    assert a["other_metric"] == "saturation_fraction" and a["max_other_diff"] == pytest.approx(0.25)
    assert b["crash_agree"] == 0 and b["max_rms_diff_m"] == 0.0
    text = "\n".join(engines_section(list(rows.values())))
    assert "commit abc1234" in text and "| a | 2 | 0.1 |" in text and "| b | 1 | 0 |" in text and "0/1" in text
    with pytest.raises(FileNotFoundError, match="no PyBullet reference sweep"):
        engines.engine_table(vector, tmp_path / "missing")
    (tmp_path / "summary.json").write_text(json.dumps({"runs": reference, "time_scale": 1.0}))
    with pytest.raises(ValueError, match="time scale 1, these runs at 0.2"):
        engines.engine_table(vector, tmp_path, time_scale=0.2)
    assert engines.default_reference(tmp_path) is None
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "summary.json").write_text("{}")
    assert engines.default_reference(tmp_path) == tmp_path / "results"


def test_ctrl_c_stops_the_batch_and_propagates(tmp_path):
    """A KeyboardInterrupt inside the batch (here from the progress callback, at the first block of steps)
    stops the sweep at once: it propagates, nothing is returned or written."""
    calls: list[float] = []

    def interrupt(cost_done: float) -> None:
        calls.append(cost_done)
        raise KeyboardInterrupt

    job = Job("paper_smc_comparison", "pd", 0, 0.15, str(tmp_path / "logs"))
    with pytest.raises(KeyboardInterrupt):
        vector_sweep.run_jobs([job], progress=interrupt)
    assert calls == [pytest.approx(job.cost() * vector_batch.CHUNK_STEPS / 750)]
    assert not (tmp_path / "logs").exists()


@pytest.mark.slow
def test_batches_on_two_processes_give_what_one_gives(tmp_path):
    """Two control rates are two batches; on two spawned processes they give the same runs as one after the other."""
    jobs = [Job("paper_smc_comparison", p, 0, 0.05, str(tmp_path)) for p in ("pd", "adrc_paper_gains")]
    ticks: list[float] = []
    parallel = vector_sweep.run_jobs(jobs, progress=ticks.append, workers=2)
    serial = vector_sweep.run_jobs(jobs, workers=1)
    assert ticks[-1] == pytest.approx(sum(j.cost() for j in jobs))
    for (e1, l1, _), (e2, l2, _) in zip(parallel, serial):
        assert e1 == e2
        assert_array_equal(l1.x1, l2.x1)


def test_a_workers_logs_come_back_through_its_file_bit_for_bit(tmp_path):
    """The logs a worker writes (``_spool_logs``) read back as they were, every array and field, and the file goes."""
    rng = np.random.default_rng(0)
    logs = []
    for n in (5, 0, 3):
        arrays = {key: rng.standard_normal((n,) if key == "t" else (n, 3 if key in ("force_world", "torque_body") else 6))
                  for key in RunLog._ARRAYS if key != "saturated"}  # fmt: skip
        logs.append(RunLog(**arrays, saturated=rng.random(n) < 0.5, mass_nominal=2.1, crashed=n == 3,
                           crash_time_s=0.2 if n == 3 else None, crash_reason="tilt" if n == 3 else None))  # fmt: skip
    outcomes = [({"run": k}, log, 0.5 * k) for k, log in enumerate(logs)]
    path = tmp_path / "batch-0.npy"
    light = vector_sweep._spool_logs(outcomes, path)
    assert all(len(log) == 0 for _, log, _ in light)  # what goes through the pipe holds no rows
    back = vector_sweep._unspool_logs(light, path)
    assert not path.exists()
    for (e1, l1, s1), (e2, l2, s2) in zip(outcomes, back, strict=True):
        assert (e1, s1) == (e2, s2)
        for key in RunLog._ARRAYS:
            assert getattr(l2, key).dtype == getattr(l1, key).dtype
            assert_array_equal(getattr(l2, key), getattr(l1, key))
        assert (l2.crashed, l2.crash_time_s, l2.crash_reason, l2.mass_nominal) == (
            l1.crashed, l1.crash_time_s, l1.crash_reason, l1.mass_nominal)  # fmt: skip
