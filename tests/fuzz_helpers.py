"""Shared pieces of the fuzz suite (``tests/test_fuzz_*.py``, issue 11): the oracle and the input strategies.

What each example must do: succeed, or raise ``ValueError`` / ``TypeError`` (``RuntimeError`` for
lifecycle errors) whose message names the argument. Nothing else passes: no other exception, no NaN or
inf in an observation, a reward or an action, no numpy overflow or complex-cast warning (:data:`FUZZ_MARKS`,
each fuzz module's ``pytestmark``), and no example over 1 s (the hypothesis deadline of the ``ci`` profile
in ``conftest.py``: derandomized, a bounded number of examples). ``HYPOTHESIS_PROFILE=explore`` runs fresh
random examples, ten times as many.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import settings
from hypothesis import strategies as st

from hexa_gym.model.params import HexarotorParams
from hexa_gym.task.trajectories import Hover

FUZZ_MARKS = [
    pytest.mark.filterwarnings("error:overflow encountered:RuntimeWarning"),
    pytest.mark.filterwarnings("error:invalid value encountered:RuntimeWarning"),
    pytest.mark.filterwarnings("error:divide by zero encountered:RuntimeWarning"),
    pytest.mark.filterwarnings("error::numpy.exceptions.ComplexWarning"),
]
"""Numpy warnings that fail an example."""

NOMINAL = HexarotorParams()
HOVER = NOMINAL.hover_speed
DEFAULT_OPTIONS = {"task": Hover((0.0, 0.0, 1.0)), "duration": 10.0, "initial_state": "air"}


def budget(n: int) -> settings:
    """``n`` examples under the ``ci`` profile (100 examples), scaled with the loaded profile."""
    return settings(max_examples=max(1, n * settings.default.max_examples // 100))


# ----------------------------------------------------------------------------- the oracle
def attempt(call: Callable[[], Any], names: Iterable[str], lifecycle: bool = False) -> tuple[bool, Any]:
    """``(True, result)``, or ``(False, error)`` for an allowed error whose message names one of ``names``.

    Any other exception propagates and fails the example.
    """
    allowed: tuple[type[BaseException], ...] = (ValueError, TypeError) + ((RuntimeError,) if lifecycle else ())
    try:
        return True, call()
    except allowed as exc:
        message = str(exc)
        names = sorted(set(names))
        assert any(n in message for n in names), f"{type(exc).__name__} names none of {names}: {message}"
        return False, exc


def assert_finite(value: Any, what: str) -> None:
    arr = np.asarray(value, dtype=np.float64)
    assert np.all(np.isfinite(arr)), f"{what} is not finite: {arr}"


def check_step(out: tuple, omega_max: float | None = None) -> tuple:
    obs, reward, term, trunc, info = out
    assert_finite(obs, "observation")
    assert_finite(reward, "reward")
    if omega_max is not None:
        cmd = info["rotor_commands"]
        assert np.all((cmd >= 0.0) & (cmd <= omega_max)), f"rotor commands outside [0, omega_max]: {cmd}"
    return out


# ----------------------------------------------------------------------------- strategies
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=3),
    st.complex_numbers(max_magnitude=1e3, allow_nan=False, allow_infinity=False).filter(lambda z: z.imag != 0),
    st.just([1.0, 2.0]),
    st.just({}),
)
any_float = st.floats(allow_nan=True, allow_infinity=True)
huge_int = st.integers(-(2**80), 2**80)


def scalar(valid: st.SearchStrategy) -> st.SearchStrategy:
    """A number as a user might pass it: valid (plain or numpy), any float, a huge int, or junk."""
    small = valid.filter(lambda v: abs(v) < 1e30)
    return st.one_of(valid, valid, small.map(np.float64), small.map(np.float32), any_float, huge_int, junk)


def int_scalar(valid: st.SearchStrategy) -> st.SearchStrategy:
    return st.one_of(valid, valid, valid.map(np.int64), valid.map(float), st.integers(), huge_int, any_float, junk)


def count_scalar(valid: st.SearchStrategy) -> st.SearchStrategy:
    """A count or index (loop lengths, array sizes): like :func:`int_scalar` but never astronomically large,
    so a missing upper bound shows as a wrong result, not as an out-of-memory kill of the whole run."""
    odd = st.sampled_from([math.nan, math.inf, -math.inf, 2.5, -1.0, 0.0])
    return st.one_of(valid, valid, valid.map(np.int64), valid.map(float), st.integers(-5, 100), odd, junk)


def vector(n: int, elem: st.SearchStrategy) -> st.SearchStrategy:
    """n numbers: valid lists and arrays, lists with any floats or junk, the wrong length, or junk."""
    valid = st.lists(elem, min_size=n, max_size=n)
    return st.one_of(
        valid,
        valid,
        valid.map(np.array),
        st.lists(st.one_of(elem, any_float), min_size=n, max_size=n),
        st.lists(st.one_of(elem, junk), min_size=n, max_size=n),
        st.lists(elem, max_size=n + 2),
        junk,
        any_float,
    )


def real_range(lo: float, hi: float) -> st.SearchStrategy:
    return st.floats(lo, hi, allow_nan=False)


def hover_command(env: gym.Env) -> np.ndarray:
    """Hover speeds, or the hover wrench in wrench mode, for ``env``'s nominal params."""
    base = env.unwrapped
    if base.action_mode == "wrench":
        return np.array([0.0, 0.0, base.params.weight, 0.0, 0.0, 0.0])
    return np.full(base.params.n_rotors, base.params.hover_speed)


def near_hover(deltas: list[float]) -> np.ndarray:
    """An observation (30,) of a hover at 1 m with its reference, plus ``deltas``."""
    obs = np.zeros(30)
    obs[2] = obs[14] = 1.0
    obs[:12] += deltas[:12]
    obs[12:] += deltas[12:]
    return obs
