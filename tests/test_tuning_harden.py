"""The sensing tuner answers or says why (issue 23, items 12-14): thrust-noise warning, control_hz checks, and the
long-delay evaluation of predicted_error against the lifted one it replaces."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hexa_gym.controllers import ADRCPolicy, SMCPolicy
from hexa_gym.controllers import noise as noise_mod
from hexa_gym.controllers.gains import FeedbackGains
from hexa_gym.controllers.noise import ChannelNoise, predicted_error
from hexa_gym.controllers.tuning import THRUST_SIGMAS, channel_noises, coarse_grid, control_period
from hexa_gym.disturbances.sensing import SensingModel
from hexa_gym.model.params import HexarotorParams


def test_no_admissible_eps_warns_with_the_thrust_noise_and_the_bound() -> None:
    bound = HexarotorParams().hover_thrust / THRUST_SIGMAS
    with pytest.warns(RuntimeWarning, match=r"rotor-thrust noise of [0-9.e+]+ N std, above the bound") as rec:
        policy = ADRCPolicy.for_sensing(SensingModel(std_x1=10, std_x2=10), gains=FeedbackGains())
    assert not policy.tuning.chosen.admissible
    assert policy.tuning.chosen.thrust_std_n * THRUST_SIGMAS > HexarotorParams().hover_thrust
    assert f"{bound:.3g} N" in " ".join(str(w.message) for w in rec)


def test_smc_without_admissible_layer_warns_too() -> None:
    with pytest.warns(RuntimeWarning, match="no phi on the grid is admissible"):
        SMCPolicy.for_sensing(SensingModel(std_x1=10, std_x2=10))


@pytest.mark.parametrize("hz", [0, -250, float("nan"), float("inf"), "250", True])
@pytest.mark.parametrize("cls", [ADRCPolicy, SMCPolicy])
def test_for_sensing_refuses_a_control_hz_that_is_not_positive(cls, hz) -> None:
    with pytest.raises(ValueError, match="control_hz"):
        cls.for_sensing("rotors", control_hz=hz)


def test_control_period_takes_numpy_scalars_and_prefers_control_dt() -> None:
    assert control_period(np.int64(250)) == 1.0 / 250
    assert control_period(np.float32(500.0)) == 1.0 / 500
    assert control_period(None, 0.002) == 0.002
    assert control_period() == 1.0 / 250


def _eso(eps: float) -> tuple[float, float, float]:
    return (3.0 / eps, 3.0 / eps**2, 1.0 / eps**3)


@pytest.mark.parametrize("rate_hz", [None, 100.0])
@pytest.mark.parametrize("delay", [20, 30])
@pytest.mark.parametrize("channel", [0, 2, 5])
def test_long_delay_path_matches_the_lifted_lyapunov_answer(monkeypatch, rate_hz, delay, channel) -> None:
    """Above LONG_DELAY_STEPS (lowered here to 16) the frequency-domain path answers; at moderate delays the lifted
    path still can, and both must agree (stability, noise RMS, command RMS, step peak)."""
    g = FeedbackGains()
    noise = channel_noises(SensingModel(std_x1=0.01, std_x2=0.02, delay_s=delay * 0.004, rate_hz=rate_hz), 0.004)
    args = (g.kp[channel], g.kd[channel], 0.004, 0.03, noise[channel], _eso(0.3), 0.2)
    monkeypatch.setattr(noise_mod, "LONG_DELAY_STEPS", 16)
    fast = predicted_error(*args)
    monkeypatch.setattr(noise_mod, "LONG_DELAY_STEPS", 10**6)
    exact = predicted_error(*args)
    assert fast.stable == exact.stable
    if exact.stable:
        assert math.isnan(fast.radius)
        assert_allclose([fast.noise_rms, fast.command_rms, fast.step_peak],
                        [exact.noise_rms, exact.command_rms, exact.step_peak], rtol=1e-6)  # grid tail, radius 0.9999  # fmt: skip
    else:
        assert fast.radius == 1.0 and math.isinf(fast.noise_rms)


def test_a_ten_second_delay_is_found_unstable_without_the_big_matrix() -> None:
    g = FeedbackGains()
    p = predicted_error(g.kp[0], g.kd[0], 0.004, 0.03, ChannelNoise(var_y=1e-4, delay=2500), _eso(0.3), 0.2)
    assert not p.stable and math.isinf(p.total)


def test_long_delays_score_a_coarse_grid_that_keeps_both_ends() -> None:
    grid = tuple(float(v) for v in np.geomspace(0.03, 0.3, 31))
    short = channel_noises(SensingModel(delay_s=0.008), 0.004)
    long = channel_noises(SensingModel(delay_s=1.0), 0.004)
    assert coarse_grid(grid, short) == grid
    picked = coarse_grid(grid, long)
    assert picked[0] == grid[0] and picked[-1] == grid[-1] and len(picked) < len(grid) // 4


@pytest.mark.parametrize("delay_s", [1.0, 10.0])
def test_for_sensing_answers_for_a_long_delay_and_warns_it_is_unstable(delay_s) -> None:
    with pytest.warns(RuntimeWarning, match="no eps on the grid gives a stable sampled loop"):
        policy = ADRCPolicy.for_sensing(SensingModel(std_x1=0.01, delay_s=delay_s), gains=FeedbackGains())
    assert not policy.tuning.chosen.stable


@pytest.mark.parametrize("rate_hz", [None, 100.0])
@pytest.mark.parametrize("delay", [70, 130])
@pytest.mark.parametrize("eps", [0.03, 0.3])
def test_the_cheap_instability_certificate_never_contradicts_the_unit_circle_count(rate_hz, delay, eps) -> None:
    """certainly_unstable (a circle beyond the unit one, the determinant lemma) says True only where the exact
    count on the unit circle finds roots outside; and its determinant is that of the lifted N."""
    from hexa_gym.controllers.delay import certainly_unstable, fast_det, lifted_couplings, lifted_N, unstable_count

    g = FeedbackGains()
    noise = channel_noises(SensingModel(delay_s=delay * 0.004, rate_hz=rate_hz), 0.004)[0]
    cores = [noise_mod._core_matrices(g.kp[0], g.kd[0], 0.004, 0.03, _eso(eps), r, None) for r in noise.refresh]
    w = 1.01 * np.exp(1j * np.linspace(0.1, 6.0, 5))
    nc = cores[0][0].shape[0]
    lifted = np.linalg.det(lifted_N(lifted_couplings(cores, delay), nc, len(cores) * nc, w))
    assert_allclose(fast_det(cores, delay, w), lifted, rtol=1e-9)
    if certainly_unstable(cores, delay):
        assert unstable_count(cores, delay)[0] > 0


@pytest.mark.parametrize(
    "cls, model",
    [
        (SMCPolicy, SensingModel(std_x1=0.01, delay_s=10.0)),
        (SMCPolicy, SensingModel(std_x1=0.01, delay_s=1.0, rate_hz=20.0)),
        (ADRCPolicy, SensingModel(std_x1=0.01, delay_s=10.0, rate_hz=20.0)),
    ],
)
def test_for_sensing_answers_for_the_longest_delays_with_every_candidate_unstable(cls, model) -> None:
    """The largest delay SensingModel accepts, and long delays behind a slow sensor (258 s and 28 s before the
    delay-free evaluation of :mod:`hexa_gym.controllers.delay`; experiments/tuner_speed.py prints the times):
    the tuner answers, and says no candidate gives a stable loop."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        policy = cls.for_sensing(model)
    assert not policy.tuning.chosen.stable
    assert not any(c.stable for c in policy.tuning.candidates)


def _cores(channel: int, delay: int, rate_hz, eps: float | None, tau: float = 0.0125):
    """The phases of one channel (ADRC at ``eps``, or SMC's boundary layer at phi = 1 with ``eps=None``)."""
    from hexa_gym.controllers.gains import SMCGains

    noise = channel_noises(SensingModel(delay_s=delay * 0.004, rate_hz=rate_hz), 0.004)[channel]
    if eps is None:
        eq = SMCGains.scaled_to_authority().boundary_layer_equivalent()
        args = (0.0, 0.0, 0.004, tau, None)
        sw = (eq.kp[channel], eq.kd[channel])
    else:
        g = FeedbackGains()
        args, sw = (g.kp[channel], g.kd[channel], 0.004, tau, _eso(eps)), None
    return [noise_mod._core_matrices(*args, r, sw) for r in noise.refresh]


@pytest.mark.parametrize(
    "rate_hz, delay, channel, eps",
    [(r, d, c, e) for r, d in ((None, 250), (100.0, 130)) for c, e in ((0, 0.3), (0, None), (3, 0.03))]
    + [(None, 70, 0, 0.3), (None, 70, 0, None)],  # (the lifted count is the costly part: cheap cases only)
)
def test_the_delay_free_determinant_and_its_verdicts_agree_with_the_lifted_count(rate_hz, delay, channel, eps) -> None:
    """DelayFreePart's det N equals the lifted one; the sector never finds more roots than the whole outside of the
    unit circle holds, and the unit-circle verdict is the lifted count's."""
    from hexa_gym.controllers.delay import (
        DelayFreePart,
        lifted_couplings,
        lifted_N,
        roots_in_sector,
        unit_circle_verdict,
        unstable_count,
    )

    cores = _cores(channel, delay, rate_hz, eps)
    part = DelayFreePart(cores, delay)
    w = np.exp(1j * np.linspace(0.1, 6.0, 7)) * np.array([1.0, 1.01, 1.5, 0.999, 1.0, 3.0, 1.2])
    nc = cores[0][0].shape[0]
    lifted = np.linalg.det(lifted_N(lifted_couplings(cores, delay), nc, len(cores) * nc, w))
    assert_allclose(part.det(w), lifted, rtol=1e-9)
    exact = unstable_count(cores, delay)[0]
    sector = roots_in_sector(part, delay)
    assert sector is None or 0 <= sector <= exact
    verdict = unit_circle_verdict(cores, delay)
    assert verdict is None or verdict == (exact > 0)


def test_the_step_peak_by_doubling_is_the_step_by_step_run() -> None:
    from hexa_gym.controllers.noise import _loop_matrices, step_peak

    g = FeedbackGains()
    for rate_hz, delay in ((None, 0), (50.0, 5), (20.0, 2)):
        noise = channel_noises(SensingModel(delay_s=delay * 0.004, rate_hz=rate_hz), 0.004)[0]
        mats = [_loop_matrices(g.kp[0], g.kd[0], 0.004, 0.0125, _eso(0.1), delay, r) for r in noise.refresh]
        s, peak = np.zeros(mats[0][0].shape[0]), 0.0
        for k in range(750):
            T, _, Bw, _ = mats[k % len(mats)]
            s = T @ s + Bw[:, 0] * 0.2
            peak = max(peak, abs(float(s[0])))
        assert_allclose(step_peak([(T, Bw[:, 0] * 0.2) for T, _, Bw, _ in mats], 750), peak, rtol=1e-12)


@pytest.mark.parametrize("cls", [ADRCPolicy, SMCPolicy])
def test_for_sensing_takes_control_hz_none_as_the_default_rate(cls) -> None:
    """``control_hz=None`` (as the tuning rules read it) is the default 250 Hz, for the tuning and the policy alike."""
    model = SensingModel(std_x1=0.01, delay_s=0.02, rate_hz=50.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        none = cls.for_sensing(model, control_hz=None)
        default = cls.for_sensing(model)
    assert none.control_dt == default.control_dt == 1.0 / 250
    assert none.tuning.value == default.tuning.value
