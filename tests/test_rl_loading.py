"""Loading a checkpoint for prediction builds no torch optimizer: the Adam of its policy is built on first use,
with the saved state, and behaves as the one SB3's own load builds."""

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch as th  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402

from hexa_gym.rl.end_to_end import EndToEndPolicy  # noqa: E402
from hexa_gym.rl.loading import DeferredAdam, load_ppo  # noqa: E402
from hexa_gym.rl.policy import ResidualPolicy  # noqa: E402

CHECKPOINTS = [ResidualPolicy.DEFAULT_CHECKPOINT, EndToEndPolicy.DEFAULT_CHECKPOINT]


def test_loading_both_shipped_checkpoints_does_not_import_torchs_compiler():
    code = (
        "import sys\n"
        "from hexa_gym.rl.policy import ResidualPolicy\n"
        "from hexa_gym.rl.end_to_end import EndToEndPolicy\n"
        "ResidualPolicy.load(); EndToEndPolicy.load()\n"
        "print('torch._dynamo' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip().splitlines()[-1] == "False"


@pytest.mark.parametrize("path", CHECKPOINTS, ids=lambda p: p.stem)
def test_deferred_optimizer_predicts_steps_and_saves_as_sb3s_own_load(path, tmp_path):
    ours, theirs = load_ppo(str(path)), PPO.load(str(path), device="cpu")
    assert isinstance(ours.policy.optimizer, DeferredAdam)
    obs = np.random.default_rng(0).normal(size=(32,) + ours.observation_space.shape).astype(np.float32)
    np.testing.assert_array_equal(ours.predict(obs, deterministic=True)[0], theirs.predict(obs, deterministic=True)[0])
    # one Adam step on the same loss from the same saved state moves the parameters alike
    for model in (ours, theirs):
        opt = model.policy.optimizer
        assert opt.param_groups[0]["lr"] == pytest.approx(theirs.policy.optimizer.param_groups[0]["lr"])
        opt.zero_grad()
        actions, values, _ = model.policy(th.as_tensor(obs), deterministic=True)
        (actions.square().sum() + values.square().sum()).backward()
        opt.step()
    for a, b in zip(ours.policy.parameters(), theirs.policy.parameters(), strict=True):
        np.testing.assert_allclose(a.detach().numpy(), b.detach().numpy(), rtol=0, atol=1e-7)
    ours.save(str(tmp_path / "again.zip"))  # the built optimizer's state goes into the file
    again = PPO.load(str(tmp_path / "again.zip"), device="cpu")
    np.testing.assert_array_equal(again.predict(obs, deterministic=True)[0], ours.predict(obs, deterministic=True)[0])


def test_deferred_adam_keeps_a_state_given_before_it_is_built():
    w = th.nn.Parameter(th.ones(3))
    real = th.optim.Adam([w], lr=0.1)
    w.grad = th.ones(3)
    real.step()
    deferred = DeferredAdam([w], lr=0.1)
    deferred.load_state_dict(real.state_dict(), strict=True)
    assert deferred.__dict__["_optimizer"] is None  # nothing built yet
    assert deferred.state_dict()["state"][0]["step"] == real.state_dict()["state"][0]["step"]
    with pytest.raises(AttributeError):
        deferred.__missing_dunder__  # noqa: B018
