"""The input side of every policy's SB3-style ``predict``: one observation or a batch, and ``episode_start``.

:func:`observation_batch` turns what a caller passes to ``predict(observation, state, episode_start)``
into a checked ``(n_envs, 30)`` float64 batch and an ``(n_envs,)`` bool mask of the envs whose episode
starts, or raises a ``TypeError``/``ValueError`` naming ``observation`` or ``episode_start``. The
classical policies (:mod:`hexa_gym.controllers`) and :class:`hexa_gym.rl.ResidualPolicy` share it, and
:func:`renew_memory` (with :func:`list_memory`), which keeps their per-env internal state in step with
``episode_start`` and with the number of envs.

Example
-------
>>> import numpy as np
>>> from hexa_gym.controllers.policy_io import observation_batch
>>> batch, starts, single = observation_batch(np.zeros(30), episode_start=True)
>>> batch.shape, starts.tolist(), single
((1, 30), [True], True)
>>> batch, starts, single = observation_batch(np.zeros((4, 30)), episode_start=[True, False, False, True])
>>> batch.shape, starts.tolist(), single
((4, 30), [True, False, False, True], False)
>>> memories = renew_memory(None, starts, *list_memory(dict))  # 4 envs, none yet: 4 new memories
>>> memories[1]["count"] = 7
>>> renew_memory(memories, np.array([False, False, True, False]), *list_memory(dict))
[{}, {'count': 7}, {}, {}]
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hexa_gym.task.observation import FIELD_NAMES, OBS_SIZE

Array = NDArray[np.float64]

OBS_LIMIT = 1.0e6
"""Largest magnitude accepted in an observation entry (m, rad, m/s ...); beyond it the laws overflow."""

_SHAPE_MESSAGE = f"observation must have shape ({OBS_SIZE},) or (n_envs, {OBS_SIZE}), got"


def check_observation_values(batch: Array, limit: float = OBS_LIMIT) -> None:
    """``ValueError`` naming the fields of ``batch`` (..., 30) that are NaN, inf or beyond ``limit`` in magnitude.

    No sum decides an error, so a huge finite entry is never reported as non-finite: the sum of squares only
    accepts quickly (it is at most ``limit**2`` only if every entry is within ``limit``; NaN fails the
    comparison), and otherwise ``max(|obs|)`` decides.
    """
    # the sum of squares only for one observation: a BLAS dot on a large batch may start threads that fight
    # over a small machine's cores (milliseconds, seen under load); max(|obs|) is a plain reduction
    one = batch.size <= OBS_SIZE
    if not batch.size or (one and np.vdot(batch, batch) <= limit * limit) or float(np.abs(batch).max()) <= limit:
        return
    flat = batch.reshape(-1, OBS_SIZE)
    nonfinite = sorted(set((np.flatnonzero(~np.isfinite(flat)) % OBS_SIZE).tolist()))
    if nonfinite:
        raise ValueError(f"observation has non-finite entries: {', '.join(FIELD_NAMES[j] for j in nonfinite)}")
    huge = sorted(set((np.flatnonzero(np.abs(flat) > limit) % OBS_SIZE).tolist()))
    raise ValueError(
        f"observation entries {', '.join(FIELD_NAMES[j] for j in huge)} exceed {limit:g} in magnitude "
        "(m, rad, m/s, rad/s): not a state this airframe can be in"
    )


def episode_starts(episode_start: Any, n: int, single: bool) -> NDArray[np.bool_]:
    """``episode_start`` (None, a bool, or one bool per env) as an ``(n,)`` bool mask."""
    if episode_start is None or episode_start is False:
        return np.zeros(n, dtype=bool)
    if episode_start is True:
        return np.ones(n, dtype=bool)
    es = np.asarray(episode_start)
    if es.dtype.kind not in "biuf":
        raise TypeError(f"episode_start must be a bool or an array of bools, got {episode_start!r}")
    if single and es.size != 1:
        raise ValueError(f"episode_start must be a bool (or one value) for a single observation, got shape {es.shape}")
    if es.size not in (1, n):
        raise ValueError(f"episode_start must be a bool or have shape ({n},) for {n} envs, got {es.shape}")
    return np.broadcast_to(es.reshape(-1).astype(bool), (n,))


def observation_batch(
    observation: Any, episode_start: Any = None, limit: float = OBS_LIMIT
) -> tuple[Array, NDArray[np.bool_], bool]:
    """Check ``predict``'s inputs: ``(batch, starts, single)``.

    Parameters
    ----------
    observation:
        One observation, shape (30,), or a batch, shape (n_envs, 30), of real numbers (:mod:`hexa_gym.task.observation`).
    episode_start:
        None, a bool, or shape (n_envs,) (a single observation takes one value only).
    limit:
        Largest magnitude of an entry (:data:`OBS_LIMIT`).

    Returns
    -------
    batch:
        float64, shape (n_envs, 30) (a view of a single observation as one row).
    starts:
        bool, shape (n_envs,): True where that env's internal state must be reset before acting.
    single:
        True if ``observation`` was one observation (return one action, not a batch).
    """
    try:
        raw = np.asarray(observation)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise ValueError(f"{_SHAPE_MESSAGE} {observation!r} ({exc})") from None
    if raw.dtype.kind not in "fiu":
        raise TypeError(f"observation must hold real numbers, got dtype {raw.dtype}")
    obs = raw.astype(np.float64, copy=False)
    single = obs.ndim == 1
    batch = obs.reshape(1, -1) if single else obs
    if batch.ndim != 2 or batch.shape[1] != OBS_SIZE or batch.shape[0] < 1:
        raise ValueError(f"{_SHAPE_MESSAGE} {obs.shape}")
    check_observation_values(batch, limit)
    return batch, episode_starts(episode_start, batch.shape[0], single), single


def renew_memory(
    memory: Any,
    starts: NDArray[np.bool_],
    new: Callable[[int], Any],
    reset: Callable[[Any, Any], None],
    size: Callable[[Any], int] = len,
) -> Any:
    """A policy's internal state for the ``len(starts)`` envs of this ``predict`` call.

    Parameters
    ----------
    memory:
        The state kept since the last call, or None (none yet, or kept for another kind of call).
    starts:
        The mask of :func:`observation_batch`: True where that env's episode starts.
    new:
        ``new(n)``: a fresh state for ``n`` envs.
    reset:
        ``reset(memory, mask)``: renew, in place, the envs where ``mask`` is True.
    size:
        ``size(memory)``: how many envs ``memory`` holds (default ``len``).

    Returns
    -------
    ``new(n)`` if ``memory`` is None or holds another number of envs, else ``memory``, reset where ``starts``.
    """
    n = starts.shape[0]
    if memory is None or size(memory) != n:
        return new(n)
    if starts[0] if n == 1 else starts.any():
        reset(memory, starts)
    return memory


def list_memory(new_one: Callable[[], Any]) -> tuple[Callable[[int], list], Callable[[list, Any], None]]:
    """``(new, reset)`` for :func:`renew_memory` when the state is a list of one ``new_one()`` per env."""

    def new(n: int) -> list:
        return [new_one() for _ in range(n)]

    def reset(memories: list, mask: Any) -> None:
        for i in np.flatnonzero(mask):
            memories[i] = new_one()

    return new, reset
