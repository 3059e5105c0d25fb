"""A local Ray started by the project binds to 127.0.0.1 with the dashboard off, or says at start what listens where
(issue 23, item 19)."""

from __future__ import annotations

import warnings

import pytest

from hexa_gym.evaluation.ray_backend import is_loopback, listening_sockets, warn_if_not_loopback

pytest.importorskip("psutil")


def test_loopback_addresses() -> None:
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("127.0.1.1")
    assert not is_loopback("0.0.0.0") and not is_loopback("::") and not is_loopback("192.0.2.2")


def test_the_warning_names_every_socket_beyond_loopback() -> None:
    rows = [("raylet", 7, "::", 4000), ("gcs_server", 8, "127.0.0.1", 6379), ("agent", 9, "192.0.2.2", 5000)]
    with pytest.warns(RuntimeWarning, match=r"raylet \(pid 7\) on :::4000, agent \(pid 9\) on 192.0.2.2:5000"):
        assert warn_if_not_loopback(rows) == [rows[0], rows[2]]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert warn_if_not_loopback(rows[1:2]) == []


def test_a_local_ray_listens_on_loopback_or_warns_naming_each_socket() -> None:
    pytest.importorskip("ray")
    import ray

    from hexa_gym.evaluation.ray_backend import ray_session

    if ray.is_initialized():
        pytest.skip("a Ray session is already open in this process")
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        with ray_session(None, 1):
            sockets = listening_sockets()
    ray_procs = [row for row in sockets if "ray" in row[0] or "gcs" in row[0]]
    assert ray_procs, "found no listening socket of the Ray processes this test started"
    wide = [row for row in sockets if not is_loopback(row[2])]
    text = " ".join(str(w.message) for w in rec if issubclass(w.category, RuntimeWarning))
    if wide:  # Ray cannot keep to loopback: every such socket is named at start
        for name, pid, ip, port in wide:
            assert f"{name} (pid {pid}) on {ip}:{port}" in text
    else:
        assert "listens beyond loopback" not in text
