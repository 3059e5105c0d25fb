"""TiltedHexarotorVectorEnv: Gymnasium 1.x vector semantics, per-env params and wrenches, bad input."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hexa_gym  # noqa: F401
from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.trajectories import Hover
from hexa_gym.vector import BatchParams, TiltedHexarotorVectorEnv

P = HexarotorParams()


def hover(n: int) -> np.ndarray:
    return np.full((n, 6), P.hover_speed)


def test_make_vec_returns_the_vector_engine_by_default_and_by_name():
    for mode in (None, "vector_entry_point"):
        envs = gym.make_vec("TiltedHexarotor-v0", num_envs=3, vectorization_mode=mode, duration=1.0)
        assert isinstance(envs, TiltedHexarotorVectorEnv)
        obs, _ = envs.reset(seed=1)
        assert obs.shape == (3, 30) and envs.observation_space.shape == (3, 30)
        assert envs.action_space.shape == (3, 6)
        assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP


def test_next_step_autoreset_like_sync_vector_env():
    """Episode end at step 5 (truncation); the next step resets that env: reward 0, not done, t = 0."""
    envs = TiltedHexarotorVectorEnv(2, duration=5 / 250)
    envs.reset(seed=0)
    for _ in range(5):
        obs, rew, term, trunc, info = envs.step(hover(2))
    assert trunc.all() and not term.any()
    assert_allclose(info["sim_time"], 5 / 250)
    obs, rew, term, trunc, info = envs.step(hover(2) * 0.0)  # ignored: these envs reset
    assert_allclose(rew, 0.0)
    assert not (term.any() or trunc.any())
    assert_allclose(info["sim_time"], 0.0)
    assert_allclose(obs[:, :3], [[0, 0, 1]] * 2, atol=1e-12)
    assert envs.just_reset.all()


def test_masked_reset_keeps_the_other_vehicles_pending_autoreset():
    """As SyncVectorEnv: a reset with reset_mask resets only those envs; an env whose episode just ended and was
    not in the mask still autoresets at the next step (it is never stepped past its end)."""
    envs = TiltedHexarotorVectorEnv(2, duration=5 / 250)
    envs.reset(seed=0)
    for _ in range(5):
        _, _, _, trunc, _ = envs.step(hover(2))
    assert trunc.all()
    _, info = envs.reset(options={"reset_mask": np.array([False, True])})
    assert_allclose(info["sim_time"][1], 0.0)
    obs, rew, term, trunc, info = envs.step(hover(2))
    assert rew[0] == 0.0 and not (term[0] or trunc[0])  # vehicle 0: the pending autoreset, not a 6th step
    assert_allclose(info["sim_time"], [0.0, 1 / 250])
    assert envs.just_reset.tolist() == [True, False]


def test_crash_terminates_and_names_the_reason():
    """Rotors stopped in the air: free fall from 1 m, ground impact after take-off height was cleared."""
    envs = TiltedHexarotorVectorEnv(2, duration=5.0)
    envs.reset(seed=0)
    actions = hover(2)
    actions[1] = 0.0
    for _ in range(200):
        obs, rew, term, trunc, info = envs.step(actions)
        if term.any():
            break
    assert term.tolist() == [False, True]
    assert info["crash_reason"][1] == "ground_impact"
    # free fall with the motor lag: the impact comes after sqrt(2 * 0.88 / g) = 0.42 s
    assert info["sim_time"][1] > np.sqrt(2 * 0.88 / P.g)
    assert rew[1] < -5.0


def test_seeding_matches_single_envs():
    """reset(seed=s) starts vehicle i as TiltedHexarotorEnv.reset(seed=s + i) with the same init_noise."""
    envs = TiltedHexarotorVectorEnv(3, init_noise=(0.2, 0.1))
    obs, _ = envs.reset(seed=10)
    for i in range(3):
        single = TiltedHexarotorEnv(init_noise=(0.2, 0.1))
        o, _ = single.reset(seed=10 + i)
        assert_allclose(obs[i], o, atol=1e-12)
        single.close()
    assert not np.allclose(obs[0, :3], obs[1, :3])


def test_per_env_mass_gives_its_own_acceleration():
    """Same hover command, masses m0 and 1.2 m0: the heavier one accelerates down at g (1 - 1/1.2)."""
    batch = BatchParams.from_arrays(P, 2, mass=[P.mass, 1.2 * P.mass])
    envs = TiltedHexarotorVectorEnv(2, true_params=batch, initial_state={"rotor_speeds": [P.hover_speed] * 6})
    envs.reset(seed=0)
    for _ in range(25):  # 100 physics steps
        envs.step(hover(2))
    z = envs.true_state.position[:, 2]
    a = -P.g * (1 - 1 / 1.2)
    assert_allclose(z - 1.0, [0.0, a * 1e-6 * 100 * 101 / 2], rtol=1e-6, atol=1e-9)
    envs.reset()  # true_params given at construction survive resets
    assert_allclose(envs.true_params.mass, [P.mass, 1.2 * P.mass])


def test_per_env_wrench_and_effectiveness():
    envs = TiltedHexarotorVectorEnv(3)
    envs.reset(seed=0)
    envs.set_external_wrench("push", np.array([[0.21, 0, 0], [0, 0, 0], [0, 0, 0]]))
    envs.set_rotor_effectiveness([0.0, 1, 1, 1, 1, 1], env_ids=[2])
    for _ in range(25):
        envs.step(hover(3))
    s = envs.true_state
    assert_allclose(s.position[0, 0], 0.1 * 1e-6 * 100 * 101 / 2, rtol=1e-6)
    assert_allclose(s.position[1], [0, 0, 1], atol=1e-12)
    assert np.linalg.norm(s.angular_velocity_body[2]) > 0.1  # a dead rotor spins the airframe
    envs.reset()
    assert_allclose(envs.external_wrench[0], 0.0)
    assert_allclose(envs.rotor_effectiveness, 1.0)


def test_wrench_mode_hovers_with_the_weight():
    envs = TiltedHexarotorVectorEnv(2, action_mode="wrench")
    envs.reset(seed=0)
    w = np.zeros((2, 6))
    w[:, 2] = P.mass * P.g
    for _ in range(50):
        obs, *_ = envs.step(w)
    assert_allclose(obs[:, :3], [[0, 0, 1]] * 2, atol=1e-6)


@pytest.mark.parametrize(
    ("num_envs", "error"), [(0, ValueError), (-1, ValueError), (2.5, TypeError), (True, TypeError)]
)
def test_num_envs_must_be_a_positive_integer(num_envs, error):
    with pytest.raises(error, match="num_envs"):
        TiltedHexarotorVectorEnv(num_envs)


def test_bad_actions_and_arrays_raise_value_errors_naming_them():
    envs = TiltedHexarotorVectorEnv(2)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="actions must have shape"):
        envs.step(np.zeros((3, 6)))
    bad = hover(2)
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="actions must be finite"):
        envs.step(bad)
    with pytest.raises(ValueError, match="mass must have shape"):
        BatchParams.from_arrays(P, 2, mass=[2.0, 2.0, 2.0])
    with pytest.raises(ValueError, match="inertia must have shape"):
        BatchParams.from_arrays(P, 2, inertia=[0.03, 0.04, 0.1])
    with pytest.raises(ValueError, match="vehicle 1.*mass"):
        BatchParams.from_arrays(P, 2, mass=[2.0, -1.0])
    with pytest.raises(ValueError, match="force_world of 'x' must have shape"):
        envs.set_external_wrench("x", np.zeros((3, 3)))
    with pytest.raises(ValueError, match="true_params must hold 2"):
        TiltedHexarotorVectorEnv(2, true_params=BatchParams.from_params(P, 3))


def test_same_outputs_as_sync_vector_env_of_pybullet_envs_across_an_autoreset():
    """gym.make_vec(..., "sync") of PyBullet envs and the vector engine: same obs, rewards, flags, through the
    truncation at step 20, the autoreset step and after (random commands, init noise, per-env seeds)."""
    kwargs = {"duration": 20 / 250, "init_noise": (0.05, 0.02)}
    sync = gym.make_vec("TiltedHexarotor-v0", num_envs=2, vectorization_mode="sync", **kwargs)
    vec = gym.make_vec("TiltedHexarotor-v0", num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    o1, _ = sync.reset(seed=3)
    o2, _ = vec.reset(seed=3)
    assert_allclose(o2, o1, atol=1e-12)
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = P.hover_speed + rng.uniform(-20, 20, (2, 6))
        o1, r1, t1, tr1, _ = sync.step(a)
        o2, r2, t2, tr2, _ = vec.step(a)
        assert_allclose(o2, o1, atol=1e-9)
        assert_allclose(r2, r1, atol=1e-9)
        assert t2.tolist() == t1.tolist() and tr2.tolist() == tr1.tolist()
    sync.close()


def test_task_sampler_gives_each_vehicle_its_own_task_start_and_reference():
    """The public hook: vehicle i draws (task, start) from np_randoms[i] at each of its resets. A set point at
    height z_i drawn per vehicle is the reference of that vehicle only; a start 0.2 m below it is where it begins;
    after its episode (0.02 s) the next-step autoreset draws a new set point from the same stream."""

    def sampler(rng):
        z = float(rng.uniform(1.0, 3.0))
        return Hover((0.0, 0.0, z)), {"position": [0.0, 0.0, z - 0.2]}

    envs = TiltedHexarotorVectorEnv(3, duration=5 / 250, task_sampler=sampler)
    obs, _ = envs.reset(seed=2)
    z = [np.random.default_rng(2 + i).uniform(1.0, 3.0) for i in range(3)]  # what seed 2 + i draws first
    assert_allclose(obs[:, 14], z, rtol=0, atol=1e-12)
    assert_allclose(obs[:, 2], np.array(z) - 0.2, rtol=0, atol=1e-12)
    assert [t.sample(0.0).pose[2] for t in envs.tasks] == pytest.approx(z, abs=1e-12)
    for _ in range(6):  # five steps of the episode, then the autoreset step
        obs, *_ = envs.step(hover(3))
    second = [np.random.default_rng(2 + i).uniform(1.0, 3.0, 2)[1] for i in range(3)]
    assert_allclose(obs[:, 14], second, rtol=0, atol=1e-12)
    assert_allclose(obs[:, 2], np.array(second) - 0.2, rtol=0, atol=1e-12)


def test_task_sampler_bad_input_names_the_argument():
    def sampler(rng):
        return Hover((0.0, 0.0, 1.0)), "air"

    with pytest.raises(TypeError, match="task_sampler must be callable"):
        TiltedHexarotorVectorEnv(2, task_sampler=3)
    with pytest.raises(ValueError, match="task or task_sampler"):
        TiltedHexarotorVectorEnv(2, task=Hover((0.0, 0.0, 2.0)), task_sampler=sampler)
    with pytest.raises(ValueError, match="initial_state comes from the sampler"):
        TiltedHexarotorVectorEnv(2, initial_state="ground", task_sampler=sampler)
    envs = TiltedHexarotorVectorEnv(2, task_sampler=sampler)
    with pytest.raises(ValueError, match="do not apply with a task_sampler"):
        envs.reset(options={"task": Hover((0.0, 0.0, 2.0))})
    with pytest.raises(TypeError, match="task_sampler's task"):
        TiltedHexarotorVectorEnv(2, task_sampler=lambda rng: (None, "air")).reset(seed=0)


# ----------------------------------------------------------------------------- bad input (issue 23 items 5-8)
def test_batch_params_are_checked_in_the_constructor_and_from_arrays():
    base = BatchParams.from_params(P, 2)
    fields = {name: getattr(base, name) for name in BatchParams.field_names()}
    with pytest.raises(ValueError, match=r"BatchParams.inertia must have shape \(2, 3\)"):
        BatchParams(**{**fields, "inertia": np.ones(3)})
    with pytest.raises(TypeError, match="BatchParams.mass must hold real numbers"):
        BatchParams(**{**fields, "mass": np.array([2.0, 2.0j])})
    with pytest.raises(TypeError, match="mass must hold real numbers"):
        BatchParams.from_arrays(P, 2, mass=np.array([2.0, 2.0 + 1j]))
    with pytest.raises(ValueError, match=r"num_envs must be an integer in \[1"):
        BatchParams.from_arrays(P, 0)
    assert BatchParams(**{**fields, "mass": [2, 3]}).mass.dtype == np.float64


def test_env_ids_are_integer_indices_or_a_mask_and_empty_changes_nothing():
    envs = TiltedHexarotorVectorEnv(2)
    envs.reset(seed=0)
    heavy = HexarotorParams(mass=2.5)
    with pytest.raises(TypeError, match="env_ids must be integer indices"):
        envs.set_true_params(heavy, env_ids=[0.5])
    with pytest.raises(ValueError, match="env_ids must be integer indices"):
        envs.set_true_params(heavy, env_ids=[2])
    envs.set_true_params(heavy, env_ids=[])
    assert_allclose(envs.true_params.mass, [P.mass, P.mass])
    envs.set_true_params(heavy, env_ids=np.array([False, True]))
    assert_allclose(envs.true_params.mass, [P.mass, 2.5])
    with pytest.raises(TypeError, match="force_world of 'x' must hold real numbers"):
        envs.set_external_wrench("x", np.array([1j, 0, 0]))


@pytest.mark.parametrize(
    ("seed", "error", "match"),
    [([0, 1.7], TypeError, r"seed\[1\]"), ([0, -1], ValueError, r"seed\[1\]"), (-1, ValueError, "seed"),
     ([0], ValueError, "list of 2"), (1.5, TypeError, "seed"), (True, TypeError, "seed")],
)  # fmt: skip
def test_bad_reset_seeds_are_refused(seed, error, match):
    with pytest.raises(error, match=match):
        TiltedHexarotorVectorEnv(2).reset(seed=seed)


def test_reset_seeds_accept_numpy_integers_and_none_entries():
    a, _ = TiltedHexarotorVectorEnv(2, init_noise=(0.1, 0.0)).reset(seed=[np.int64(4), 5])
    b, _ = TiltedHexarotorVectorEnv(2, init_noise=(0.1, 0.0)).reset(seed=4)
    assert_allclose(a, b)


@pytest.mark.parametrize("mask", [[np.nan, 1.0], [1, 0], "ab"])
def test_a_reset_mask_must_be_bool(mask):
    envs = TiltedHexarotorVectorEnv(2)
    envs.reset(seed=0)
    with pytest.raises(TypeError, match="reset_mask must be a"):
        envs.reset(options={"reset_mask": mask})


@pytest.mark.parametrize("mask", [[True, False], [False, False]])
def test_vehicles_never_reset_cannot_be_left_out_or_stepped(mask):
    """A masked first reset is refused (naming the vehicles), and stepping still asks for a reset: no vehicle
    flies from the all-zero state below the ground."""
    envs = TiltedHexarotorVectorEnv(2)
    with pytest.raises(ValueError, match=r"leaves out vehicles \[1\]|leaves out vehicles \[0, 1\]"):
        envs.reset(options={"reset_mask": np.array(mask)})
    with pytest.raises(RuntimeError, match="call reset"):
        envs.step(hover(2))
    envs.reset(seed=0)
    obs, _ = envs.reset(options={"reset_mask": np.array([False, False])})  # later: a no-op
    assert_allclose(obs[:, 2], [1.0, 1.0])


def test_info_has_every_key_of_the_single_env_with_vector_masks():
    envs = TiltedHexarotorVectorEnv(2)
    _, info = envs.reset(seed=0)
    envs.set_external_wrench("w", (1.0, 0.0, 0.0), (0.0, 0.0, 0.1))
    *_, info = envs.step(hover(2))
    single = TiltedHexarotorEnv()
    _, single_info = single.reset(seed=0)
    single.close()
    assert {k for k in info if not k.startswith("_")} == set(single_info)
    assert all(info[f"_{k}"].all() for k in single_info)
    assert_allclose(info["external_force_world"], [[1.0, 0.0, 0.0]] * 2)
    assert_allclose(info["external_torque_body"], [[0.0, 0.0, 0.1]] * 2)
    assert info["saturated"].shape == (2, 6) and not info["saturated"].any()


def test_rows_of_some_vehicles_set_their_wrench_and_the_step_applies_the_sum_of_every_source():
    """A subset's rows (``env_ids``) are that source's whole wrench (zero elsewhere); the sources add up, what
    ``external_wrench`` reads right after a set is what the next step applies, and a known force gives the known
    acceleration on those vehicles only (free fall otherwise, the rotors stopped)."""
    env = TiltedHexarotorVectorEnv(4, duration=1.0, initial_state={"position": (0.0, 0.0, 5.0)})
    env.reset(seed=0)
    ids = np.array([1, 3])
    env.set_checked_external_wrench("a", np.array([[2.1, 0.0, 0.0], [0.0, 4.2, 0.0]]), np.zeros((2, 3)), env_ids=ids)
    env.set_checked_external_wrench("b", np.array([2.1, 0.0, 0.0]), np.zeros(3), env_ids=np.array([1]))  # (3,): all
    force, torque = env.external_wrench
    assert_allclose(force, [[0, 0, 0], [4.2, 0, 0], [0, 0, 0], [0, 4.2, 0]], rtol=0, atol=1e-15)
    assert_allclose(torque, 0.0, rtol=0, atol=0)
    _, _, _, _, info = env.step(np.zeros((4, 6)))
    assert_allclose(info["external_force_world"], force, rtol=0, atol=0)
    acc = env.true_state.velocity / env.control_dt  # from rest over one control step
    assert_allclose(acc[:, :2], force[:, :2] / P.mass, rtol=1e-9, atol=1e-12)
    env.set_checked_external_wrench("a", np.zeros((2, 3)), np.zeros((2, 3)), env_ids=ids)  # replaces a's rows
    assert_allclose(env.external_wrench[0], [[0, 0, 0], [2.1, 0, 0], [0, 0, 0], [0, 0, 0]], rtol=0, atol=0)


class _GoesNaN:
    """A task with ``sample_many`` whose reference is NaN in z from ``t_bad`` on (a user's broken trajectory)."""

    def __init__(self, t_bad: float) -> None:
        self.t_bad = t_bad

    def sample(self, t: float):
        from hexa_gym.task.trajectories import Reference

        z = math.nan if t >= self.t_bad else 1.0
        return Reference(np.array([0.0, 0.0, z, 0.0, 0.0, 0.0]), np.zeros(6), np.zeros(6))

    def sample_many(self, t):
        out = np.zeros((len(t), 18))
        out[:, 2] = np.where(np.asarray(t) >= self.t_bad, math.nan, 1.0)
        return out


def test_a_fixed_task_that_turns_non_finite_mid_flight_stops_at_that_step_naming_it():
    from hexa_gym.task.trajectories import Hover
    from hexa_gym.vector.tasks import FixedTaskVectorEnv

    env = FixedTaskVectorEnv([Hover(), _GoesNaN(0.1), Hover()], "air", duration=1.0)
    env.reset(seed=0)
    hover = np.full((3, 6), env.params.hover_speed)
    for _ in range(24):  # up to t = 0.096 s: finite
        obs, *_ = env.step(hover)
    assert np.isfinite(obs).all()
    with pytest.raises(ValueError, match=r"pose\[2\]"):
        env.step(hover)  # t = 0.1 s
