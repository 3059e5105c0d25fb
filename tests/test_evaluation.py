"""The comparison end to end: scenarios, the runner, the CLI's checks and its outputs (--quick: time scale 0.2)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hexa_gym.evaluation import POLICIES, SCENARIO_NAMES, Job, PolicySpec, RunLog, get_scenario, run_one
from hexa_gym.evaluation.cli import main
from hexa_gym.evaluation.metrics import METRIC_UNITS
from hexa_gym.evaluation.scenarios import QUICK_TIME_SCALE, flyable_frequency

EXPECTED_SCENARIOS = {
    "paper_tracking", "paper_tracking_stress", "paper_wind_shear", "paper_wind_blow", "paper_payload",
    "paper_smc_comparison", "dryden", "sensor_noise", "model_mismatch", "motor_fault", "combined",
    "realistic_tracking", "realistic_wind_shear", "realistic_wind_blow", "realistic_payload",
}  # fmt: skip
DOCUMENTED_KEYS = {
    "rms_position_error_m", "max_position_error_m", "steady_state_position_error_m", "max_lateral_deviation_m",
    "recovery_time_s", "estimate_error_rms_n", "saturation_fraction", "crashed", "crash_time_s",
    "rms_attitude_error_deg", "max_attitude_error_deg", "control_effort",
}  # fmt: skip
FIGURES = {
    "fig4_tracking_error.png", "fig5_tracking_path.png", "fig6_wind_shear.png", "fig7_wind_blow.png",
    "fig8_rotor_speeds_wind.png", "fig9_payload.png", "fig10_payload_rotors.png", "fig11_adrc_vs_smc.png",
    "comparison_rms.png",
}  # fmt: skip


def test_names_and_paper_timings():
    assert set(SCENARIO_NAMES) == EXPECTED_SCENARIOS
    assert set(POLICIES) == {"adrc", "adrc_paper_gains", "smc", "pd", "rl_residual", "rl_policy"}
    shear = get_scenario("paper_wind_shear")
    assert shear.events_s[0] == 31.0 and shear.events_s[-1] == 45.0  # eq. 41 on 31-45 s
    assert get_scenario("paper_wind_blow").events_s == (22.0, 32.0)  # eq. 42
    assert get_scenario("paper_payload").observer_on_after_s == 10.0
    # the lemniscate's peak acceleration is 3 a (2 pi f)^2 (a = 1.4 m); the flyable bound is 0.6 of the weakest
    # lateral authority g tan(20 deg) / 2 (docs/paper-notes.md#e8), on a 0.01 Hz grid
    f_max = math.sqrt(0.6 * 9.81 * math.tan(math.radians(20.0)) / 2.0 / (3.0 * 1.4)) / (2.0 * math.pi)
    assert flyable_frequency() == math.floor(f_max * 100) / 100 == 0.08  # docs/paper-notes.md#e8
    stress = get_scenario("paper_tracking_stress")
    assert stress.task.segments[2].f_t == 0.5
    with pytest.raises(ValueError, match="valid scenarios: paper_tracking"):
        get_scenario("hover")


def test_realistic_cases_repeat_the_paper_cases_with_rotors_sensing():
    from hexa_gym.wrappers import SensorNoise

    for name in ("tracking", "wind_shear", "wind_blow", "payload"):
        paper, real = get_scenario(f"paper_{name}"), get_scenario(f"realistic_{name}")
        assert real.paper_case == paper.name and real.sensing == "rotors"
        assert real.task is not None and real.duration_s == paper.duration_s and real.events_s == paper.events_s
        assert real.wrappers[:-1] == paper.wrappers
        assert real.wrappers[-1].factory is SensorNoise and real.wrappers[-1].kwargs == {"preset": "rotors"}
        assert real.claims == paper.claims
    assert get_scenario("sensor_noise").wrappers[0].kwargs == {}  # SensorNoise defaults


def test_policies_are_told_the_sensing_model_only():
    import gymnasium as gym

    from hexa_gym.disturbances.sensing import SensingModel
    from hexa_gym.evaluation.policies import sensing_model_of
    from hexa_gym.wrappers import SensorNoise, WindShear

    env = SensorNoise(WindShear(gym.make("TiltedHexarotor-v0")), preset="rotors")
    assert sensing_model_of(env) == SensingModel.preset("rotors")
    adrc = POLICIES["adrc"].build(env, 0.0)
    smc = POLICIES["smc"].build(env, 0.0)
    assert adrc.observer_gains.eps > 0.03 and adrc.tuning is not None
    assert smc.tuning is not None and smc.gains.phi[0] == smc.tuning.value
    plain = gym.make("TiltedHexarotor-v0")
    assert sensing_model_of(plain) is None
    assert POLICIES["adrc"].build(plain, 0.0).observer_gains.eps == 0.03
    env.close()
    plain.close()


@pytest.mark.parametrize("argv, match", [
    (["--scenarios", "nope"], "valid scenarios: paper_tracking, paper_tracking_stress"),
    (["--policies", "adrc", "lqr"], "valid policies: adrc, adrc_paper_gains, smc, pd, rl_residual"),
])  # fmt: skip
def test_unknown_names_list_the_valid_ones(argv, match, tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        main([*argv, "--out", str(tmp_path)])
    assert err.value.code == 2
    assert match in capsys.readouterr().err


def test_out_that_is_a_file_fails_before_simulating(tmp_path, capsys, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setattr("hexa_gym.evaluation.comparison.run_sweep", lambda *a, **k: pytest.fail("simulated"))
    with pytest.raises(SystemExit):
        main(["--out", str(blocker / "results"), "--quick"])
    assert "not writable" in capsys.readouterr().err


class _Dropper:
    """Commands zero rotor speed after 1 s: the airframe falls and hits the ground."""

    def reset(self) -> None:
        self.n = 0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.n = getattr(self, "n", 0) + 1
        return np.full(6, 700.0 if self.n < 250 else 0.0, dtype=np.float32), state


class _Raiser:
    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        raise RuntimeError("policy blew up")


@pytest.mark.parametrize("policy, reason", [(_Dropper, "ground_impact"), (_Raiser, "error")])
def test_a_crashing_policy_is_recorded_not_raised(policy, reason, tmp_path, monkeypatch):
    monkeypatch.setitem(POLICIES, "bad", PolicySpec("bad", "test", 250, lambda env, on: policy()))
    entry = run_one(Job("paper_smc_comparison", "bad", 0, QUICK_TIME_SCALE, log_dir=str(tmp_path)))
    m = entry["metrics"]
    assert m["crashed"] is True and m["crash_reason"] == reason
    assert (
        m["crash_time_s"] is not None
        and m["crash_time_s"] < get_scenario("paper_smc_comparison", quick=True).duration_s
    )
    log = RunLog.load(tmp_path / "paper_smc_comparison__bad__seed0.npz")
    assert log.crashed and (reason != "error" or "policy blew up" in log.error)


def test_run_logs_truth_not_the_noisy_measurement(tmp_path):
    entry = run_one(Job("sensor_noise", "pd", 1, QUICK_TIME_SCALE, log_dir=str(tmp_path)))
    log = RunLog.load(tmp_path / entry["log"].split("/")[-1])
    assert len(log) == round(get_scenario("sensor_noise", quick=True).duration_s * 250)
    # the truth is smooth: finite differences of the logged position match the logged velocity
    dpos = np.diff(log.x1[:, :3], axis=0) / 0.004
    np.testing.assert_allclose(dpos[200:], log.x2[201:, :3], atol=0.05)
    assert np.all(np.isnan(log.estimate))  # PD has no observer


def test_quick_sweep_writes_every_output_and_is_reproducible(tmp_path):
    out1, out2 = tmp_path / "a", tmp_path / "b"
    args = ["--quick", "--policies", "adrc", "smc", "--seeds", "0", "--no-progress"]
    assert main([*args, "--out", str(out1), "--workers", "2"]) == 0
    for name in ("summary.json", "metrics.csv", "report.md", "README_table.md", "timing.json"):
        assert (out1 / name).is_file(), name
    assert {p.name for p in (out1 / "figures").iterdir()} == FIGURES
    summary = json.loads((out1 / "summary.json").read_text())
    assert {"runs", "versions"} <= set(summary) and "numpy" in summary["versions"]
    assert len(summary["runs"]) == 2 * len(SCENARIO_NAMES)
    for run in summary["runs"]:
        assert {"scenario", "policy", "seed", "metrics"} <= set(run)
        assert DOCUMENTED_KEYS <= set(run["metrics"]) and set(run["metrics"]) == set(METRIC_UNITS)
        assert (out1 / run["log"]).is_file()
    # the short versions still show the paper's physics
    m = {(r["scenario"], r["policy"]): r["metrics"] for r in summary["runs"]}
    weight_n = 2.1 * 9.81  # the SMESO carries the weight: no gravity compensation (docs/paper-notes.md#e6)
    assert m["paper_wind_shear", "adrc"]["estimate_weight_n"] == pytest.approx(-weight_n, rel=0.01)
    assert m["model_mismatch", "adrc"]["estimate_weight_n"] == pytest.approx(-1.2 * weight_n, rel=0.01)  # mass +20 %
    # SMC's boundary layer leaves g phi / (K_z Lambda_z) = 9.81 * 1 / (20 * 10) m in z; ADRC about 0 (E10)
    assert m["paper_smc_comparison", "smc"]["steady_state_position_error_m"] == pytest.approx(0.049, rel=0.2)
    assert m["paper_smc_comparison", "adrc"]["steady_state_position_error_m"] < 0.005
    assert m["paper_tracking", "adrc"]["window_max_position_error_m"] < 0.03  # the paper's 3 cm, at the same peak
    report = (out1 / "report.md").read_text()
    for case in ("paper_tracking", "paper_wind_shear", "paper_wind_blow", "paper_payload", "paper_smc_comparison"):
        assert f"### `{case}`" in report
    assert "Gains and rates" in report and "control 250 Hz" in report
    # same seeds, one process instead of two: the same numbers
    sub = ["--scenarios", "paper_payload", "sensor_noise"]
    assert main([*args, *sub, "--out", str(out2), "--workers", "1"]) == 0
    again = {
        (r["scenario"], r["policy"]): r["metrics"] for r in json.loads((out2 / "summary.json").read_text())["runs"]
    }
    first = {(r["scenario"], r["policy"]): r["metrics"] for r in summary["runs"]}
    assert again == {k: first[k] for k in again}


def test_update_readme_replaces_only_the_marked_block(tmp_path):
    from hexa_gym.evaluation.report import README_END, README_START, update_readme

    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\n{README_START}\nold table\n{README_END}\n\n## after\n")
    table = tmp_path / "README_table.md"
    table.write_text("| new | table |\n")
    update_readme(readme, table)
    assert readme.read_text() == f"# title\n\n{README_START}\n| new | table |\n{README_END}\n\n## after\n"
    readme.write_text("# no markers\n")
    with pytest.raises(ValueError, match="no results block"):
        update_readme(readme, table)


def test_readme_without_markers_fails_before_simulating(tmp_path, capsys, monkeypatch):
    readme = tmp_path / "README.md"
    readme.write_text("# nothing to replace\n")
    monkeypatch.setattr("hexa_gym.evaluation.comparison.run_sweep", lambda *a, **k: pytest.fail("simulated"))
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path / "out"), "--publish", "--readme", str(readme)])
    assert "no results block" in capsys.readouterr().err
