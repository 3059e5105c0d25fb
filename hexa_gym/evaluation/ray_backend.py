"""The Ray backend of :func:`~hexa_gym.evaluation.runner.run_sweep`: one Ray task per run.

Ray does the scheduling; this module only opens the session and hands back results as they
complete. Without an address a local Ray starts with ``workers`` CPUs and is shut down at the end;
with one (``ray start --head`` prints it) the sweep joins that cluster and uses all its CPUs. A Ray
session already open in this process (``ray.is_initialized()``) is used as it is and left open.

Every task ships this process's ``hexa_gym`` package (Ray ``py_modules``), so the nodes run the
same code as the driver; they need the same Python packages installed (``pip install -e ".[ray]"``).
Tasks return the run's entry and its log, and the driver writes the logs, so nothing is written on
the nodes and the outputs are the same as with local processes.
"""

from __future__ import annotations

import contextlib
import os
import socket
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from hexa_gym.evaluation.workers import WORKER_ENV

RAY_EXTRA_HINT = (
    "Ray is not installed; install the ray extra: pip install -e \".[ray]\" (or pip install 'hexa_gym[ray]')"
)
"""What ``--backend ray`` says when ``import ray`` fails."""

JOIN_TIMEOUT_S = 20.0
"""How long joining the cluster at ``--address`` may take before it is given up (s)."""

JOIN_TRIES = 10
"""How many times (about 1 s apart) Ray tries to join the cluster at ``--address`` before giving up."""

CONNECT_TIMEOUT_S = 5.0
"""How long the TCP probe of ``--address`` waits before the address is called unreachable (s)."""


LOCAL_RAY_IP = "127.0.0.1"
"""The address a local Ray started here binds to (with the dashboard off): nothing listens beyond this machine."""

TOKEN_PATH = Path.home() / ".ray" / "auth_token"
"""Where ``ray start --head`` saves the cluster's authentication token (copy it to the other nodes)."""


def _use_token_if_available() -> None:
    """Authenticate with the cluster's token when one is at hand and ``RAY_AUTH_MODE`` is not set.

    Ray does this itself for ``address="auto"`` only; an explicit address would otherwise connect
    without the token and be refused. (Ray's own helper; a Ray without token authentication has no
    such module and needs nothing.)
    """
    try:
        from ray._private.authentication.authentication_token_setup import (
            maybe_enable_token_auth_if_token_available,
        )
    except ImportError:
        return
    maybe_enable_token_auth_if_token_available(warn_if_disabled=False)


def require_ray() -> Any:
    """``import ray``, or ``RuntimeError`` naming the ``ray`` extra."""
    try:
        import ray
    except ImportError as exc:
        raise RuntimeError(RAY_EXTRA_HINT) from exc
    return ray


def split_address(address: str) -> tuple[str, int] | None:
    """``(host, port)`` of a Ray address (``host:port``, ``ray://host:port``); ``None`` for ``auto``/``local``."""
    if address in ("auto", "local"):
        return None
    hostport = address.split("://", 1)[-1].rstrip("/")
    host, _, port = hostport.rpartition(":")
    if not host:
        host, port = hostport, "10001" if address.startswith("ray://") else "6379"
    if not port.isdigit() or not (0 < int(port) < 65536):
        raise ValueError(f"--address {address!r} must look like HOST:PORT (e.g. 127.0.0.1:6379), got port {port!r}")
    return host.strip("[]"), int(port)


def check_reachable(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Fail fast with ``ConnectionError`` if nothing listens at ``address`` (a TCP connect, ``timeout_s``)."""
    target = split_address(address)
    if target is None:
        return
    try:
        with socket.create_connection(target, timeout=timeout_s):
            pass
    except OSError as exc:
        raise ConnectionError(
            f"no Ray cluster reachable at --address {address} ({exc}); start one with `ray start --head` "
            "and pass the address it prints"
        ) from exc


def runtime_env() -> dict[str, Any]:
    """The Ray job's runtime env: this process's ``hexa_gym`` package and one BLAS thread per worker."""
    import hexa_gym

    return {"py_modules": [str(Path(hexa_gym.__file__).parent)], "env_vars": dict(WORKER_ENV)}


def _init_within(ray: Any, timeout_s: float, **kwargs: Any) -> None:
    """``ray.init(**kwargs)``, or ``TimeoutError`` after ``timeout_s``.

    Ray's own retries can take more than a minute against a port that accepts connections and never
    answers, so the join runs in a daemon thread (Ray supports that) and is abandoned at the deadline.
    """
    outcome: dict[str, BaseException] = {}

    def join() -> None:
        try:
            ray.init(**kwargs)
        except BaseException as exc:  # handed to the caller's thread
            outcome["error"] = exc

    thread = threading.Thread(target=join, name="ray-join", daemon=True)
    thread.start()
    thread.join(timeout_s)
    if thread.is_alive():
        raise TimeoutError(f"no answer within {timeout_s:g} s")
    if "error" in outcome:
        raise outcome["error"]


def listening_sockets() -> list[tuple[str, int, str, int]]:
    """``(process name, pid, address, port)`` of every listening TCP socket of this process and its descendants
    (a local Ray's GCS, raylet, agents and workers are); empty without ``psutil``."""
    try:
        import psutil
    except ImportError:
        return []
    me = psutil.Process()
    rows = []
    for proc in [me, *me.children(recursive=True)]:
        try:
            name = proc.name()
            conns = proc.net_connections(kind="inet")
        except psutil.Error:
            continue
        rows += [(name, proc.pid, c.laddr.ip, c.laddr.port) for c in conns if c.status == psutil.CONN_LISTEN]
    return sorted(set(rows))


def is_loopback(address: str) -> bool:
    """Whether a listening address is reachable from this machine only (127.0.0.0/8 or ::1)."""
    import ipaddress

    try:
        return ipaddress.ip_address(address.split("%", 1)[0]).is_loopback
    except ValueError:
        return False


def warn_if_not_loopback(sockets: list[tuple[str, int, str, int]]) -> list[tuple[str, int, str, int]]:
    """``RuntimeWarning`` listing the sockets of a local Ray that listen beyond loopback; returns them."""
    wide = [row for row in sockets if not is_loopback(row[2])]
    if wide:
        import warnings

        where = ", ".join(f"{name} (pid {pid}) on {ip}:{port}" for name, pid, ip, port in wide)
        warnings.warn(
            f"the local Ray was asked to bind to {LOCAL_RAY_IP} with the dashboard off, but it listens beyond "
            f"loopback: {where} (docs/evaluation.md#ray-on-loopback); run it behind a firewall or on a trusted "
            "network",
            RuntimeWarning,
            stacklevel=3,
        )
    return wide


@contextlib.contextmanager
def ray_session(address: str | None, workers: int) -> Iterator[Any]:
    """An open Ray session: the one already open, the cluster at ``address``, or a local one.

    A session this opens ships :func:`runtime_env`; one already open must import the same
    ``hexa_gym`` on its workers (open it with this function, e.g. ``with ray_session(None, 2): ...``).
    """
    ray = require_ray()
    if ray.is_initialized():
        yield ray
        return
    opts: dict[str, Any] = {"include_dashboard": False, "logging_level": "WARNING", "runtime_env": runtime_env()}
    if address:
        check_reachable(address)
        _use_token_if_available()
        # Ray tries to reach the cluster once a second, 20 times by default; this variable is its knob
        os.environ.setdefault("RAY_gcs_server_port_wait_time_s", str(JOIN_TRIES))
        try:
            _init_within(ray, JOIN_TIMEOUT_S, address=address, **opts)
        except Exception as exc:  # ConnectionError, or Ray's AuthenticationError when a token is missing
            raise ConnectionError(
                f"could not join the Ray cluster at --address {address}: {type(exc).__name__}: {exc}. "
                "If the cluster uses token "
                f"authentication (`ray start --head` does by default), its token must be in {TOKEN_PATH} "
                "or RAY_AUTH_TOKEN on this machine"
            ) from exc
    else:
        ray.init(num_cpus=workers, _node_ip_address=LOCAL_RAY_IP, **opts)
        warn_if_not_loopback(listening_sockets())
    try:
        yield ray
    finally:
        ray.shutdown()


def ray_map(
    fn: Callable[[Any], Any], items: list[Any], workers: int = 2, address: str | None = None
) -> Iterator[tuple[int, Any]]:
    """``(k, fn(items[k]))`` as the Ray tasks complete; a task that failed inside Ray yields its exception.

    Tasks are submitted in the order of ``items`` (put the longest first); each asks for one CPU.
    """
    with ray_session(address, workers) as ray:
        task = ray.remote(fn).options(num_cpus=1)
        refs = {task.remote(item): k for k, item in enumerate(items)}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    try:
                        yield refs[ref], ray.get(ref)
                    except ray.exceptions.RayError as exc:  # worker or node died (after Ray's own retries)
                        yield refs[ref], exc
        except BaseException:  # Ctrl-C, SIGTERM, or the caller stopped: cancel what is left, on a cluster too
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            raise
