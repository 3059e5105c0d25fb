"""Fuzz the vector engine beside the single env (issue 23 item 5): its constructor (against the single env's
verdict on the same arguments), actions, ``BatchParams``, ``set_true_params``, ``set_external_wrench``, reset seeds
and masks. The oracle and the strategies are those of ``test_fuzz_env.py`` (``fuzz_helpers.py``).
"""

from __future__ import annotations

import dataclasses

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from fuzz_helpers import FUZZ_MARKS, HOVER, NOMINAL, attempt, budget, check_step, count_scalar, junk, real_range
from fuzz_helpers import vector as vector_of
from hypothesis import given
from hypothesis import strategies as st
from test_fuzz_env import make_kwargs

from hexa_gym.envs.tilted_hexarotor import TiltedHexarotorEnv
from hexa_gym.vector import BatchParams, TiltedHexarotorVectorEnv

pytestmark = FUZZ_MARKS

N = 3


def _verdict(build):
    try:
        return build(), None
    except (TypeError, ValueError, RuntimeError) as exc:
        return None, exc


@pytest.fixture(scope="module", autouse=True)
def compiled_kernel():
    """Run one example's work once before the examples (compiling the numba kernel, where numba is installed, and
    PyBullet's first connection are not an example's cost)."""
    test_the_constructor_gives_the_single_envs_verdict.hypothesis.inner_test({})
    test_the_constructor_gives_the_single_envs_verdict.hypothesis.inner_test({"action_mode": "wrench"})


@budget(60)
@given(make_kwargs)
def test_the_constructor_gives_the_single_envs_verdict(kwargs):
    """Every set of constructor arguments: the vector env accepts it exactly when the single env does, else raises
    the same error (render_mode aside: the vector engine does not render)."""
    kwargs = {k: v for k, v in kwargs.items() if k != "render_mode"}
    vector, e2 = _verdict(lambda: TiltedHexarotorVectorEnv(N, **kwargs))
    single, e1 = _verdict(lambda: TiltedHexarotorEnv(**kwargs))
    if single is not None:
        single.close()
    assert (type(e1), str(e1)) == (type(e2), str(e2))
    if vector is None:
        assert any(name in str(e2) for name in kwargs), str(e2)
        return
    ok, out = attempt(lambda: vector.reset(seed=0), ["task", "initial_state", "euler_rates", "velocity"])
    if ok:
        command = np.zeros(6)
        command[:] = HOVER
        if vector.action_mode == "wrench":
            command = np.array([0.0, 0.0, NOMINAL.weight, 0.0, 0.0, 0.0])
        check_step(vector.step(np.tile(command, (N, 1))), NOMINAL.omega_max)


@budget(20)
@given(num_envs=count_scalar(st.integers(1, 8)), engine=st.one_of(st.sampled_from(["auto", "numpy", "numba"]), junk))
def test_num_envs_and_engine_are_checked(num_envs, engine):
    ok, env = attempt(lambda: TiltedHexarotorVectorEnv(num_envs, engine=engine), ["num_envs", "engine"])
    if ok:
        assert env.num_envs == int(num_envs)


batch_actions = st.one_of(
    hnp.arrays(
        dtype=st.sampled_from([np.float64, np.float32, np.int64, np.uint8, np.complex128, np.bool_]),
        shape=st.sampled_from([(N, 6), (N, 6), (N, 6), (6,), (N,), (N - 1, 6), (N, 7), ()]),
    ),
    st.lists(st.lists(st.one_of(real_range(-100.0, 2000.0), st.floats()), min_size=6, max_size=6), min_size=N,
             max_size=N),
    junk,
)  # fmt: skip


@pytest.fixture(scope="module", params=["speeds", "wrench"])
def envs(request):
    env = TiltedHexarotorVectorEnv(N, action_mode=request.param, duration=1e3)
    env.reset(seed=0)
    return env


@budget(80)
@given(actions=batch_actions)
def test_actions_step_or_raise_naming_them(envs, actions):
    ok, out = attempt(lambda: envs.step(actions), ["actions"])
    if ok:
        check_step(out, NOMINAL.omega_max)
        if envs.action_mode == "speeds":
            a = np.asarray(actions, dtype=float)
            assert np.all(out[4]["saturated"] == ((out[4]["rotor_commands"] <= 0) | (out[4]["rotor_commands"] >= 1500)))
            assert np.all(out[4]["n_clipped"] == np.count_nonzero((a < 0) | (a > NOMINAL.omega_max), axis=1))
    envs.reset(seed=0)


per_vehicle = st.one_of(
    vector_of(N, real_range(0.5, 5.0)),
    hnp.arrays(st.sampled_from([np.float64, np.complex128, np.bool_, np.int64]), st.sampled_from([(N,), (N, 3), (0,)])),
)


@budget(40)
@given(field=st.sampled_from(["mass", "inertia", "k_f", "tau_up", "alpha_deg", "speed"]), value=per_vehicle,
       num_envs=count_scalar(st.just(N)))  # fmt: skip
def test_batch_params_from_arrays_validate_or_raise_naming_the_field(field, value, num_envs):
    ok, batch = attempt(lambda: BatchParams.from_arrays(NOMINAL, num_envs, **{field: value}), [field, "num_envs"])
    if ok:
        assert batch.num_envs == N and getattr(batch, field).dtype == np.float64


@budget(30)
@given(mass=per_vehicle, inertia=per_vehicle)
def test_the_batch_params_constructor_checks_kinds_and_shapes(mass, inertia):
    base = BatchParams.from_params(NOMINAL, N)
    fields = {name: getattr(base, name) for name in BatchParams.field_names()}
    ok, batch = attempt(lambda: BatchParams(**{**fields, "mass": mass, "inertia": inertia}), ["mass", "inertia"])
    if ok:
        assert batch.mass.shape == (N,) and batch.inertia.shape == (N, 3)


env_ids = st.one_of(
    st.none(),
    st.lists(st.integers(-2, N + 1), max_size=4),
    st.lists(st.floats(-1, N), max_size=3),
    hnp.arrays(st.sampled_from([np.bool_, np.int64, np.float64]), st.sampled_from([(N,), (N + 1,), (2,), ()])),
    junk,
)


@budget(40)
@given(ids=env_ids, mass=st.one_of(real_range(0.5, 4.0), st.floats()))
def test_set_true_params_takes_integer_ids_or_a_mask(ids, mass):
    env = TiltedHexarotorVectorEnv(N, engine="numpy")
    env.reset(seed=0)
    before = env.true_params.mass.copy()
    ok, _ = attempt(
        lambda: env.set_true_params(dataclasses.replace(NOMINAL, mass=mass), env_ids=ids), ["env_ids", "mass"]
    )
    if ok:
        chosen = np.zeros(N, bool)
        chosen[
            np.arange(N) if ids is None else np.asarray(ids, dtype=np.intp if np.asarray(ids).dtype != bool else bool)
        ] = True
        np.testing.assert_allclose(env.true_params.mass, np.where(chosen, mass, before))
        check_step(env.step(np.full((N, 6), HOVER)))


@budget(40)
@given(force=st.one_of(vector_of(3, real_range(-50, 50)), hnp.arrays(
    st.sampled_from([np.float64, np.complex128, np.bool_, np.int64]), st.sampled_from([(3,), (N, 3), (3, N), (N,)])
)))  # fmt: skip
def test_set_external_wrench_takes_real_finite_forces(force):
    env = TiltedHexarotorVectorEnv(N, engine="numpy")
    env.reset(seed=0)
    ok, _ = attempt(lambda: env.set_external_wrench("fuzz", force_world=force), ["force_world"])
    if ok:
        assert np.all(np.isfinite(env.external_wrench[0]))
        check_step(env.step(np.full((N, 6), HOVER)))


seeds = st.one_of(
    st.none(), st.integers(-3, 2**40), st.lists(st.one_of(st.none(), st.integers(-2, 9), st.floats(0, 3)), max_size=4),
    junk,
)  # fmt: skip
masks = st.one_of(
    st.none(),
    hnp.arrays(st.sampled_from([np.bool_, np.float64, np.int64]), st.sampled_from([(N,), (N + 1,), ()])),
    st.lists(st.sampled_from([True, False, np.nan, 1]), min_size=N, max_size=N),
    junk,
)


@budget(60)
@given(first=st.booleans(), seed=seeds, mask=masks)
def test_reset_seeds_and_masks_reset_or_raise_naming_them(first, seed, mask):
    env = TiltedHexarotorVectorEnv(N, engine="numpy", init_noise=(0.05, 0.05))
    if not first:
        env.reset(seed=0)
    options = None if mask is None else {"reset_mask": mask}
    ok, out = attempt(lambda: env.reset(seed=seed, options=options), ["seed", "reset_mask"])
    if ok:  # every vehicle has a start: stepping is allowed and nobody is below the ground
        obs, *_ = check_step(env.step(np.full((N, 6), HOVER)))
        assert np.all(obs[:, 2] > 0.05)
    elif first:
        with pytest.raises(RuntimeError, match="reset"):
            env.step(np.full((N, 6), HOVER))
