"""Your controller in the comparison (issue 19): a policy in a file outside the package, through ``--policy``, a
study file and ``compare()``, reaches summary.json, metrics.csv, report.md and the figures; bad input exits 2 with
one line naming it and writes nothing."""

from __future__ import annotations

import csv
import itertools
import json
import sys
import textwrap
from pathlib import Path

import pytest

import hexa_gym.evaluation.comparison as comparison
from hexa_gym.evaluation import POLICIES, Job, compare, get_scenario, run_one
from hexa_gym.evaluation.cli import COMPLETE, main
from hexa_gym.evaluation.scenarios import _BY_NAME, SCENARIO_NAMES

USER_MODULE = '''
"""A user's own controller and scenario, outside the package."""
import dataclasses

import numpy as np

from hexa_gym.controllers import PDPolicy
from hexa_gym.evaluation import get_scenario


class MyPD:
    """PD on the reference, in the SB3 predict signature (wraps hexa_gym's PD)."""

    def __init__(self, env):
        self.pd = PDPolicy.from_env(env)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        action, _ = self.pd.predict(np.asarray(observation), episode_start=episode_start)
        return action, state


def make(env):
    """my PD controller"""
    return MyPD(env)


def no_predict(env):
    return object()


def short_hover():
    return dataclasses.replace(get_scenario("sensor_noise"), description="my short hover", duration_s=5.0)


NOT_CALLABLE = 3
'''

_counter = itertools.count()
TINY = ["--quick", "--scenarios", "paper_smc_comparison", "--seeds", "0", "--no-progress"]


@pytest.fixture
def user_module(tmp_path, monkeypatch):
    """A module of the user's own written into a temporary folder that is the working directory; its name is new
    for each test (Python caches modules by name). Registered plug-ins are removed after."""
    name = f"my_controllers_{next(_counter)}"
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(USER_MODULE))
    monkeypatch.chdir(tmp_path)
    before_policies, before_scenarios = set(POLICIES), set(_BY_NAME)
    yield name
    for extra in set(POLICIES) - before_policies:
        del POLICIES[extra]
    for extra in set(_BY_NAME) - before_scenarios:
        del _BY_NAME[extra]
    sys.modules.pop(name, None)


@pytest.fixture
def figures_seen(monkeypatch):
    """The policies each call of make_figures was given (the real figures are still drawn)."""
    import hexa_gym.evaluation.plots as plots

    seen = []
    real = plots.make_figures

    def recording(out, runs, scenarios, policies, *args, **kwargs):
        paths = real(out, runs, scenarios, policies, *args, **kwargs)
        seen.append((list(policies), sorted({r["policy"] for r in runs}), [p.name for p in paths]))
        return paths

    monkeypatch.setattr(plots, "make_figures", recording)
    return seen


def _check_outputs(out: Path, name: str, figures_seen: list) -> None:
    assert (out / COMPLETE).is_file()
    summary = json.loads((out / "summary.json").read_text())
    assert name in {r["policy"] for r in summary["runs"]}
    mine = next(r for r in summary["runs"] if r["policy"] == name)
    assert mine["metrics"]["crashed"] is False, mine.get("error")
    assert summary["git"] is None or len(summary["git"]["commit"]) == 40
    with (out / "metrics.csv").open() as fh:
        assert name in {row["policy"] for row in csv.DictReader(fh)}
    report = (out / "report.md").read_text()
    assert f"`{name}`" in report or f"| {name} " in report or name in report
    assert "Source:" in report and "Source:" in (out / "README_table.md").read_text()
    policies, flown, figures = figures_seen[-1]
    assert name in policies and name in flown and figures
    assert all((out / "figures" / f).is_file() for f in figures)


@pytest.mark.slow
def test_a_policy_from_a_users_file_through_the_policy_flag(user_module, tmp_path, figures_seen):
    out = tmp_path / "out"
    code = main(
        [*TINY, "--policies", "pd", "--policy", f"mypd={user_module}:make", "--workers", "1", "--out", str(out)]
    )
    assert code == 0
    _check_outputs(out, "mypd", figures_seen)
    assert POLICIES["mypd"].description == "my PD controller"  # the factory's docstring


@pytest.mark.slow
def test_a_policy_and_a_scenario_from_a_study_file_in_worker_processes(user_module, tmp_path, figures_seen):
    study = tmp_path / "study.toml"
    study.write_text(
        textwrap.dedent(f"""
        scenarios = ["short={user_module}:short_hover"]
        policies = ["pd", {{name = "studypd", factory = "{user_module}:make", control_hz = 250}}]
        seeds = [0]
        time_scale = 0.2
        workers = 2
        out = "study_out"
        progress = false
        """)
    )
    assert main(["--study", str(study)]) == 0  # plug-ins sent to 2 spawned workers
    out = tmp_path / "study_out"
    _check_outputs(out, "studypd", figures_seen)
    summary = json.loads((out / "summary.json").read_text())
    assert {r["scenario"] for r in summary["runs"]} == {"short"}
    assert {r["policy"] for r in summary["runs"]} == {"pd", "studypd"}


@pytest.mark.slow
def test_a_policy_from_a_users_file_through_compare(user_module, tmp_path, figures_seen):
    result = compare(
        policies=["pd", f"nbpd={user_module}:make"], scenarios=["paper_smc_comparison"], seeds=[0], quick=True,
        out=tmp_path / "api_out", progress=False,
    )  # fmt: skip
    assert [r["policy"] for r in result.records] == ["pd", "nbpd"]
    assert result.records[1]["crashed"] is False and "rms_position_error_m" in result.records[1]
    _check_outputs(tmp_path / "api_out", "nbpd", figures_seen)
    again = compare(policies=[f"nbpd={user_module}:make"], scenarios=["paper_smc_comparison"], seeds=[0], quick=True,
                    progress=False)  # fmt: skip
    assert again.out is None and len(again.runs) == 1  # no out: nothing written
    assert again.records[0]["rms_position_error_m"] == pytest.approx(result.records[1]["rms_position_error_m"])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--policies", "mypd"], "unknown policy 'mypd'; valid policies: adrc"),
        (["--scenarios", "nope"], "unknown scenario 'nope'; valid scenarios: paper_tracking"),
        (["--policy", "x=no_such_module_xyz:make"], "--policy 'no_such_module_xyz:make': cannot import module"),
        (["--policy", "x={mod}:missing"], "module '{mod}' has no attribute 'missing'"),
        (["--policy", "x={mod}:NOT_CALLABLE"], "is a int, not a factory"),
        (["--policy", "x={mod}"], "expected NAME=module:factory"),
        (["--policy", "adrc={mod}:make"], "'adrc' is a built-in policy"),
        (["--policy", "x={mod}:no_predict"], "the factory of policy 'x' returned object, which has no predict"),
        (["--scenario", "s={mod}:make"], "--scenario s={mod}:make: the factory raised TypeError"),
        (["--scenario", "s={mod}:NOT_CALLABLE"], "not a Scenario or a factory"),
        (["--engine", "mujoco"], "argument --engine: invalid choice: 'mujoco'"),
        (["--study", "{tmp}/missing.toml"], "cannot read it"),
        (["--readme", "README.md"], "give --publish too"),
        (["--publish", "--quick"], "--publish writes the tracked results: full-length runs only"),
    ],
    ids=[
        "policy",
        "scenario",
        "no-module",
        "no-attribute",
        "not-callable",
        "no-colon",
        "built-in",
        "no-predict",
        "scenario-factory",
        "scenario-object",
        "engine",
        "study-missing",
        "readme",
        "publish-quick",
    ],  # fmt: skip
)
def test_bad_input_exits_2_with_one_line_naming_it_and_writes_nothing(argv, message, user_module, tmp_path, capsys):
    argv = [a.format(mod=user_module, tmp=tmp_path) for a in argv]
    out = tmp_path / "out"
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(SystemExit) as err:
        main([*argv, "--no-progress", "--out", str(out)])
    assert err.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert message.format(mod=user_module, tmp=tmp_path) in last, last
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no output, no staging folder


def test_a_study_file_with_an_unknown_key_names_it_and_the_allowed_ones(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text('policies = ["pd"]\npolicy_list = ["adrc"]\n')
    with pytest.raises(SystemExit) as err:
        main(["--study", str(study), "--out", str(tmp_path / "out")])
    assert err.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert (
        "unknown key 'policy_list'; allowed keys: scenarios, policies, seeds, engine, engine_reference, out, workers"
        in last
    )
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("seeds = 3\n", "seeds must be a list of integers >= 0"),
        ("workers = true\n", "workers must be a processes"),
        ('policies = [{name = "x", factory = "m:f", gains = 1}]\n', "unknown key 'gains'; allowed: name, factory"),
        ("policies = [\n", "is not valid TOML"),
    ],
    ids=["seeds", "workers-bool", "table-key", "toml"],
)
def test_a_study_file_with_bad_values_exits_2(text, message, tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text(text)
    with pytest.raises(SystemExit) as err:
        main(["--study", str(study), "--out", str(tmp_path / "out")])
    assert err.value.code == 2
    assert message in capsys.readouterr().err.strip().splitlines()[-1]


def test_flags_override_the_study_file(tmp_path, monkeypatch):
    study = tmp_path / "s.toml"
    study.write_text('policies = ["smc"]\nscenarios = ["dryden"]\nseeds = [4]\nquick = true\n')
    seen = {}

    def prepare(**settings):
        seen.update(settings)
        raise ValueError("stop here")

    monkeypatch.setattr("hexa_gym.evaluation.cli.prepare", prepare)
    with pytest.raises(SystemExit):
        main(["--study", str(study), "--policies", "pd", "--time-scale", "0.5", "--out", str(tmp_path / "o")])
    assert seen["policies"] == ["pd"] and seen["scenarios"] == ["dryden"] and seen["seeds"] == [4]
    assert seen["time_scale"] == 0.5 and "quick" not in seen and seen["engine"] == "pybullet"


def test_run_one_and_job_refuse_an_unknown_name_listing_the_registered_ones(tmp_path):
    with pytest.raises(ValueError, match=r"unknown policy 'mypd'; registered: adrc, adrc_paper_gains, smc, pd"):
        Job("paper_smc_comparison", "mypd", 0)
    with pytest.raises(ValueError, match=r"unknown scenario 'nope'; valid scenarios: paper_tracking"):
        Job("nope", "pd", 0)
    job = Job("paper_smc_comparison", "pd", 0, 0.2, str(tmp_path))
    object.__setattr__(job, "policy", "gone")  # a name no longer registered when run_one is called
    with pytest.raises(ValueError, match=r"unknown policy 'gone'; registered: "):
        run_one(job)
    assert not list(tmp_path.iterdir())


def test_a_registered_scenario_flies_and_built_in_names_are_protected(user_module):
    from hexa_gym.evaluation import register_scenario, scenario_names

    sc = register_scenario("mine_short", lambda: get_scenario("sensor_noise"))
    assert sc.name == "mine_short" and scenario_names()[: len(SCENARIO_NAMES)] == SCENARIO_NAMES
    assert get_scenario("mine_short", 0.2).duration_s == pytest.approx(0.2 * sc.duration_s)
    with pytest.raises(ValueError, match="'dryden' is a built-in scenario"):
        register_scenario("dryden", sc)
    with pytest.raises(ValueError, match="already registered"):
        register_scenario("mine_short", sc)
    with pytest.raises(TypeError, match="returned int, not a hexa_gym.evaluation.Scenario"):
        register_scenario("bad", lambda: 3)


def test_git_state_of_a_folder_that_is_no_checkout_is_none(tmp_path):
    from hexa_gym.evaluation.runner import git_state

    assert git_state(tmp_path) is None
    assert comparison.source_line(None).startswith("Source: not a git checkout")
    assert "clean tree" in comparison.source_line({"commit": "a" * 40, "dirty": False})


def test_the_progress_bar_credits_the_runs_in_flight_and_estimates_from_the_runs_own_times(monkeypatch):
    """Two lanes, four runs of equal cost, 10 s each by their own clocks, after 5 s of worker start-up: when the
    first ends (t = 15 s) the second has run as long, so the bar stands near 2 of 4 runs and the estimate is the
    10 s that the last two take, not the 45 s that the first run's cost over the elapsed time would give."""
    import hexa_gym.evaluation.runner as runner

    clock = iter([0.0, 15.0, 15.5, 25.0, 25.5])
    monkeypatch.setattr(runner.time, "perf_counter", lambda: next(clock))
    jobs = [Job("paper_smc_comparison", "pd", seed) for seed in range(4)]
    bar = runner.CostProgress(jobs, lanes=2, enabled=False)
    cost = jobs[0].cost()
    bar.finish(0, seconds=10.0)
    assert bar.shown == pytest.approx(cost + 0.9 * cost)  # run 1 capped at 90 % of its cost
    rate = cost / 10.0
    assert bar.eta_s == pytest.approx((4 * cost - 1.9 * cost) / (2 * rate))  # 10.5 s: the truth is 10 s
    bar.finish(1, seconds=10.0)
    # run 2 took run 0's lane at 15 s, run 3 run 1's at 15.5 s
    assert bar.shown == pytest.approx(2 * cost + rate * 0.5)
    bar.finish(2, seconds=10.0)
    bar.finish(3, flown=0.5, seconds=5.0)  # cut short by a crash: its unflown half leaves the total
    assert bar.shown == pytest.approx(bar.bar.total) and bar.bar.total == pytest.approx(3.5 * cost)
    bar.close()


def test_a_run_cut_short_by_a_crash_does_not_set_the_estimate(monkeypatch):
    """Its wall time is mostly set-up: the estimate waits for a run that flew its whole time, then uses only those."""
    import hexa_gym.evaluation.runner as runner

    clock = iter([0.0, 3.0, 10.0])
    monkeypatch.setattr(runner.time, "perf_counter", lambda: next(clock))
    jobs = [Job("paper_smc_comparison", "pd", seed) for seed in range(4)]
    bar = runner.CostProgress(jobs, lanes=2, enabled=False)
    cost = jobs[0].cost()
    bar.finish(1, flown=0.1, seconds=3.0)  # a crash: 3 s for a tenth of its flight
    assert bar.eta_s is None
    bar.finish(0, seconds=10.0)
    rate = cost / 10.0
    left = bar.bar.total - bar.done_cost - min(0.9 * cost, rate * 7.0)  # run 2 in flight since t = 3 s
    assert bar.eta_s == pytest.approx(left / (2 * rate))
    bar.close()


@pytest.mark.slow
def test_the_vector_engine_runs_the_same_jobs(user_module, tmp_path):
    pytest.importorskip("hexa_gym.evaluation.vector_sweep")
    result = compare(policies=["pd", f"vecpd={user_module}:make"], scenarios=["paper_smc_comparison"], seeds=[0],
                     quick=True, engine="vector", out=tmp_path / "vec", progress=False)  # fmt: skip
    assert [r["policy"] for r in result.records] == ["pd", "vecpd"] and result.engine == "vector"
    summary = json.loads((tmp_path / "vec" / "summary.json").read_text())
    assert summary["engine"] == "vector" and len(summary["runs"]) == 2
    assert (tmp_path / "vec" / "logs" / "paper_smc_comparison__vecpd__seed0.npz").is_file()
