"""The policy registry: a plug-in defined here, the entry-point group, the errors, the per-vehicle wrapper."""

from __future__ import annotations

import ast
import pathlib
import subprocess
import sys
from importlib import metadata
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import hexa_gym  # noqa: F401  (registers the env id)
from hexa_gym.controllers import ADRCPolicy, PDPolicy, SMCPolicy
from hexa_gym.evaluation import registry
from hexa_gym.evaluation.registry import (
    POLICIES,
    PerVehiclePolicy,
    PolicyRegistry,
    UnknownPolicyError,
    check_available,
    get_policy,
    register_policy,
)
from hexa_gym.model.allocation import Allocator
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.observation import OBS_SIZE, POSITION, REF_POSE

BUILT_IN = ("adrc", "adrc_paper_gains", "smc", "pd", "rl_residual")


class HoverPD:
    """A user's single-observation policy: hover thrust plus a PD on z; counts its calls (its own state)."""

    def __init__(self, params: HexarotorParams) -> None:
        self.alloc = Allocator(params)
        self.mass = params.mass
        self.calls = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=float)
        if obs.shape != (OBS_SIZE,):
            raise ValueError(f"one observation only, got {obs.shape}")
        self.calls += 1
        ez = obs[REF_POSE][2] - obs[POSITION][2]
        wrench = np.array([0.0, 0.0, self.mass * (9.81 + 4.0 * ez), 0.0, 0.0, 0.0])
        return self.alloc.wrench_to_speeds(wrench).speeds, state


@pytest.fixture
def plugin():
    """``mypd`` registered for one test, removed after."""
    spec = register_policy("mypd", lambda env: HoverPD(env.unwrapped.params), description="a user's PD", control_hz=125)
    yield spec
    del POLICIES["mypd"]


def test_built_in_names_and_rates_are_kept():
    assert tuple(POLICIES)[: len(BUILT_IN)] == BUILT_IN
    assert {n: POLICIES[n].control_hz for n in BUILT_IN} == {
        "adrc": 250,
        "adrc_paper_gains": 1000,
        "smc": 250,
        "pd": 250,
        "rl_residual": 250,
    }


def test_a_plugin_defined_here_is_built_for_an_env_and_flies(plugin):
    assert get_policy("mypd") is plugin
    assert "mypd" in POLICIES and plugin.description == "a user's PD" and plugin.control_hz == 125
    env = gym.make("TiltedHexarotor-v0", control_hz=125, disable_env_checker=True)
    policy = plugin.build(env, 3.0)  # a factory of the env alone is not given observer_on_after_s
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        obs, _, terminated, _, _ = env.step(policy.predict(obs)[0])
        assert not terminated
    env.close()
    assert policy.calls == 50
    assert check_available("mypd") is None


def test_a_factory_of_two_arguments_is_told_when_observers_switch_on():
    seen = []

    def factory(env, observer_on_after_s):
        seen.append(observer_on_after_s)
        return PDPolicy.from_env(env)

    register_policy("two_args", factory)
    try:
        env = gym.make("TiltedHexarotor-v0", disable_env_checker=True)
        assert isinstance(POLICIES["two_args"].build(env, 2.5), PDPolicy)
        env.close()
    finally:
        del POLICIES["two_args"]
    assert seen == [2.5]


def test_unknown_name_is_a_value_error_listing_the_registered_names():
    with pytest.raises(ValueError, match=r"unknown policy 'lqr'; registered: adrc, adrc_paper_gains, smc, pd"):
        get_policy("lqr")
    with pytest.raises(KeyError):  # still a mapping
        POLICIES["lqr"]
    assert POLICIES.get("lqr") is None
    assert issubclass(UnknownPolicyError, ValueError)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"name": "my pd"}, ValueError, r"Python identifier.*'my pd'"),
        ({"name": 3}, ValueError, r"Python identifier.*3"),
        ({"factory": "not callable"}, TypeError, r"factory of policy 'x' must be callable.*str"),
        ({"control_hz": 0}, ValueError, r"control_hz of policy 'x' must be an integer in \[1, 100000\].*0"),
        ({"control_hz": 250.5}, ValueError, r"control_hz.*250.5"),
        ({"control_hz": True}, ValueError, r"control_hz.*True"),
        ({"description": None}, TypeError, r"description of policy 'x' must be a str.*NoneType"),
        ({"batched": "yes"}, TypeError, r"batched of policy 'x' must be a bool.*'yes'"),
        ({"available": 3}, TypeError, r"available of policy 'x' must be callable or None.*int"),
        ({"name": "adrc"}, ValueError, r"policy 'adrc' is already registered \(pass replace=True"),
    ],
    ids=[
        "space",
        "int-name",
        "factory",
        "hz-zero",
        "hz-float",
        "hz-bool",
        "description",
        "batched",
        "available",
        "duplicate",
    ],  # fmt: skip
)
def test_register_policy_refuses_bad_input(kwargs, error, match):
    args = {"name": "x", "factory": PDPolicy.from_env} | kwargs
    name, factory = args.pop("name"), args.pop("factory")
    with pytest.raises(error, match=match):
        register_policy(name, factory, **args)
    assert "x" not in POLICIES


def test_numpy_integer_rate_is_accepted():
    spec = register_policy("np_rate", PDPolicy.from_env, control_hz=np.int64(500))
    try:
        assert spec.control_hz == 500 and type(spec.control_hz) is int
    finally:
        del POLICIES["np_rate"]


def test_a_factory_without_predict_is_refused_naming_the_policy():
    register_policy("no_predict", lambda env: object())
    try:
        env = gym.make("TiltedHexarotor-v0", disable_env_checker=True)
        with pytest.raises(TypeError, match=r"factory of policy 'no_predict' returned object, which has no predict"):
            POLICIES["no_predict"].build(env)
        env.close()
    finally:
        del POLICIES["no_predict"]


def _entry_points_with(points):
    def entry_points(*, group=None, **kwargs):
        return [p for p in points if p.group == group]

    return entry_points


def test_entry_point_group_registers_a_package_policy_at_first_lookup(monkeypatch):
    calls = []

    def hook():
        calls.append("hook")
        register_policy("pkg_pd", PDPolicy.from_env, description="from a package", control_hz=200)

    def broken():
        raise ImportError("no module named 'missing_dep'")

    points = [
        SimpleNamespace(name="pkg", value="pkg.hexa:register", group="hexa_gym.policies", load=lambda: hook),
        SimpleNamespace(name="broken", value="broken:register", group="hexa_gym.policies", load=lambda: broken),
        SimpleNamespace(name="other", value="x:y", group="another.group", load=lambda: pytest.fail("wrong group")),
    ]
    monkeypatch.setattr(metadata, "entry_points", _entry_points_with(points))
    fresh = PolicyRegistry()
    monkeypatch.setattr(registry, "POLICIES", fresh)
    assert calls == []  # lazy: nothing loaded before the first lookup
    assert registry.get_policy("pkg_pd").control_hz == 200
    assert calls == ["hook"]
    assert list(fresh) == ["pkg_pd"]  # the broken plug-in is skipped (logged), the others stay
    assert calls == ["hook"]  # loaded once


def test_the_rl_policy_comes_through_the_declared_entry_point():
    text = pathlib.Path(__file__).parents[1].joinpath("pyproject.toml").read_text()
    assert '[project.entry-points."hexa_gym.policies"]\n' in text
    assert 'rl = "hexa_gym.rl.registration:register"' in text
    spec = POLICIES["rl_residual"]
    assert spec.factory.__module__ == "hexa_gym.rl.registration"
    assert spec.description == "PPO residual wrench on its base controller (shipped checkpoint)"


def test_rl_residual_skip_message_when_sb3_is_missing(monkeypatch):
    import importlib.util

    real_find_spec = importlib.util.find_spec

    def no_sb3(name, *args, **kwargs):
        return None if name == "stable_baselines3" else real_find_spec(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", no_sb3)
    assert check_available("rl_residual") == (
        "rl_residual skipped: stable-baselines3 is not installed (No module named 'stable_baselines3')"
    )
    monkeypatch.setitem(sys.modules, "torch", None)  # torch set to None: find_spec raises ValueError
    monkeypatch.setattr(importlib.util, "find_spec", real_find_spec)
    assert check_available("rl_policy").startswith("rl_policy skipped: torch is not installed (")


def test_checking_the_rl_policies_imports_neither_torch_nor_stable_baselines3():
    code = (
        "import sys; from hexa_gym.evaluation.registry import check_available; "
        "check_available('rl_residual'); check_available('rl_policy'); "
        "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_evaluation_never_imports_rl():
    root = pathlib.Path(__file__).parents[1] / "hexa_gym" / "evaluation"
    offenders = []
    for path in sorted(root.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [f"{path.name}: {n}" for n in names if n == "hexa_gym.rl" or n.startswith("hexa_gym.rl.")]
    assert offenders == []


def _observations(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    obs = rng.normal(scale=0.2, size=(n, OBS_SIZE))
    obs[:, 2] += 1.0
    obs[:, 14] += 1.0
    return obs


def test_per_vehicle_wrapper_equals_one_copy_per_vehicle(plugin):
    env = gym.make("TiltedHexarotor-v0", control_hz=125, disable_env_checker=True)
    batch = plugin.build_batch(env, 4)
    assert isinstance(batch, PerVehiclePolicy) and len(batch.policies) == 4
    alone = [plugin.build(env) for _ in range(4)]
    env.close()
    for step in range(3):
        obs = _observations(4, seed=step)
        actions, state = batch.predict(obs, episode_start=np.array([step == 0] * 4))
        assert state is None and actions.shape == (4, 6)
        for i in range(4):
            np.testing.assert_array_equal(actions[i], alone[i].predict(obs[i])[0])
    assert [p.calls for p in batch.policies] == [3, 3, 3, 3]


def test_per_vehicle_wrapper_keeps_each_vehicles_observer_state():
    """ADRC has an observer: one copy per vehicle gives what the batched ADRC gives, to rounding."""
    policies = PerVehiclePolicy([ADRCPolicy() for _ in range(3)])
    batched = ADRCPolicy()
    for step in range(20):
        obs = _observations(3, seed=step)
        start = np.array([step == 0, step == 0, step in (0, 10)])
        a, _ = policies.predict(obs, episode_start=start)
        b, _ = batched.predict(obs, episode_start=start)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)


def test_per_vehicle_wrapper_passes_states_per_vehicle_and_refuses_bad_shapes():
    class Echo:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.asarray(observation)[:6], (state or 0) + 1

    wrapped = PerVehiclePolicy([Echo(), Echo()])
    _, states = wrapped.predict(_observations(2), state=[0, 5])
    assert states == [1, 6]
    with pytest.raises(ValueError, match=r"observation must have shape \(2, \.\.\.\) for 2 vehicles, got \(3, 30\)"):
        wrapped.predict(_observations(3))
    with pytest.raises(ValueError, match=r"at least one policy"):
        PerVehiclePolicy([])
    with pytest.raises(TypeError, match=r"policies\[1\] has no predict method: int"):
        PerVehiclePolicy([Echo(), 3])


@pytest.mark.parametrize("name", ["adrc", "smc", "pd"])
def test_built_in_batched_policies_build_one_policy_for_a_batch(name):
    env = gym.make("TiltedHexarotor-v0", disable_env_checker=True)
    policy = POLICIES[name].build_batch(env, 8)
    env.close()
    assert isinstance(policy, (ADRCPolicy, SMCPolicy, PDPolicy))
    assert policy.predict(_observations(8))[0].shape == (8, 6)
