"""Fuzz ``ResidualPolicy.load``: checkpoints whole, empty, truncated or garbage, any metadata, any path.

The oracle and the strategies are in ``fuzz_helpers.py``.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest
from fuzz_helpers import (
    FUZZ_MARKS,
    assert_finite,
    attempt,
    budget,
    count_scalar,
    junk,
    near_hover,
    real_range,
    scalar,
    vector,
)
from hypothesis import given
from hypothesis import strategies as st

pytestmark = FUZZ_MARKS


# ----------------------------------------------------------------------------- ResidualPolicy.load
@pytest.fixture(scope="module")
def checkpoint_dir(tmp_path_factory):
    pytest.importorskip("stable_baselines3")
    from hexa_gym.rl import SHIPPED_CHECKPOINT, ResidualPolicy

    folder = tmp_path_factory.mktemp("checkpoints")
    ResidualPolicy.load()  # imports torch and SB3 once, outside the timed examples
    return folder, SHIPPED_CHECKPOINT.read_bytes(), json.loads(SHIPPED_CHECKPOINT.with_suffix(".json").read_text())


config_fields = st.fixed_dictionaries(
    {},
    optional={
        "scale": vector(6, real_range(0.1, 10.0)),
        "repeat": count_scalar(st.integers(1, 10)),
        "integral_tau_s": scalar(real_range(0.1, 10.0)),
        "clip": scalar(real_range(1.0, 20.0)),
        "action_penalty": scalar(real_range(0.0, 2.0)),
        "position_scale_m": scalar(real_range(0.01, 1.0)),
        "bogus_field": st.integers(),
    },
)
json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False), st.text(max_size=4)),
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=4), inner, max_size=3)),
    max_leaves=6,
)


def _jsonable(value: Any) -> Any:
    """What a user's JSON writer would do with numpy values and other odd types."""
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    return str(value)


@budget(30)
@given(
    zip_kind=st.sampled_from(["shipped", "shipped", "shipped", "empty", "truncated", "garbage"]),
    metadata=st.one_of(
        st.fixed_dictionaries(
            {"config": config_fields}, optional={"base": st.sampled_from(["pd", "smc", "adrc", "x", 3, None])}
        ),
        json_values,
    ),
)
def test_residual_policy_load(checkpoint_dir, zip_kind, metadata):
    from hexa_gym.rl import ResidualPolicy

    folder, shipped, _ = checkpoint_dir
    path = folder / "fuzz.zip"
    payload = {
        "shipped": shipped,
        "empty": b"",
        "truncated": shipped[: len(shipped) // 2],
        "garbage": b"PK\x03\x04junk",
    }
    path.write_bytes(payload[zip_kind])
    path.with_suffix(".json").write_text(json.dumps(metadata, default=_jsonable))
    ok, policy = attempt(lambda: ResidualPolicy.load(path), [str(path), str(path.with_suffix(".json"))])
    if ok:
        action, _ = policy.predict(near_hover([0.0] * 30))
        assert_finite(action, "action")


@budget(50)
@given(path=st.one_of(st.text(max_size=12), st.integers(), junk, st.just(""), st.just("\x00.zip")))
def test_residual_policy_load_paths(checkpoint_dir, path):
    from hexa_gym.rl import ResidualPolicy

    try:
        ok, _ = attempt(lambda: ResidualPolicy.load(path), ["path", str(path)])
    except FileNotFoundError as exc:  # the documented error for a missing file, naming it
        assert ".zip" in str(exc) or ".json" in str(exc)
        return
    assert not ok or path is None  # nothing but None (the shipped checkpoint) loads from a random name
