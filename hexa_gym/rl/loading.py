"""Loading a PPO checkpoint for prediction without building its optimizer up front.

Building any torch optimizer imports torch's compiler stack (``torch._dynamo``, with sympy: about 1.2 s on a
2-core machine) the first time in a process. A policy that only predicts never uses its optimizer, so
:func:`load_ppo` loads a checkpoint whose policy was trained with Adam (SB3's default) with a
:class:`DeferredAdam` in its place: the same Adam, with the saved state, built the first time anything asks for it
(a ``learn``, a ``save``, ``param_groups``). Predictions are those of ``PPO.load``, to the bit.
"""

from __future__ import annotations

from typing import Any

import torch as th


class DeferredAdam:
    """``torch.optim.Adam(params, **kwargs)``, built on first use; until then it holds the state it is given.

    Every attribute other than :meth:`load_state_dict` is the built optimizer's, so SB3's training and saving work
    on it unchanged (they reach the optimizer through ``param_groups``, ``zero_grad``, ``step`` and
    ``state_dict``).
    """

    def __init__(self, params: Any, **kwargs: Any) -> None:
        self.__dict__.update(_params=list(params), _kwargs=kwargs, _state=None, _optimizer=None)

    def load_state_dict(self, state_dict: dict[str, Any], strict: bool = True) -> None:
        """Keep ``state_dict`` for the optimizer (loaded into it when it is built); ``strict`` is SB3's argument for
        modules, unused."""
        if self._optimizer is None:
            self.__dict__["_state"] = state_dict
        else:
            self._optimizer.load_state_dict(state_dict)

    def built(self) -> th.optim.Adam:
        """The Adam optimizer (built now if not yet, with the state it was given)."""
        if self._optimizer is None:
            optimizer = th.optim.Adam(self._params, **self._kwargs)
            if self._state is not None:
                optimizer.load_state_dict(self._state)
            self.__dict__.update(_optimizer=optimizer, _state=None)
        return self._optimizer

    def __getattr__(self, name: str) -> Any:  # only for names not found on the instance or the class
        if name.startswith("__") or name in ("_params", "_kwargs", "_state", "_optimizer"):
            raise AttributeError(name)
        return getattr(self.built(), name)


def load_ppo(path: str) -> Any:
    """``stable_baselines3.PPO.load(path, device="cpu")``, with a :class:`DeferredAdam` for a policy trained with
    Adam (any other optimizer is built as saved)."""
    import zipfile

    from stable_baselines3 import PPO
    from stable_baselines3.common.save_util import json_to_data

    with zipfile.ZipFile(path) as archive:  # the saved policy kwargs only (PPO.load reads the parameters)
        data = json_to_data(archive.read("data").decode()) if "data" in archive.namelist() else {}
    kwargs = dict(data.get("policy_kwargs") or {})
    if kwargs.get("optimizer_class", th.optim.Adam) is not th.optim.Adam:
        return PPO.load(path, device="cpu")
    kwargs["optimizer_class"] = DeferredAdam
    return PPO.load(path, device="cpu", custom_objects={"policy_kwargs": kwargs})
