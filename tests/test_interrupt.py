"""Ctrl-C and SIGTERM stop a compare.py sweep at once and leave nothing behind (issue 23, items 17-18).

A real subprocess runs a tiny sweep on two worker processes; the test waits for the sweep to start, sends the
signal and checks the exit status, that the workers are gone and that the staging folder was removed.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from hexa_gym.evaluation.cli import remove_stale_staging

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="process groups and prctl are Linux features here")


def _start(out: Path, *args: str, workers: int = 2) -> subprocess.Popen:
    """``compare.py`` with ``args`` (default: a PyBullet sweep on two workers), once it has started ``workers``
    worker processes."""
    args = args or ("--quick", "--scenarios", "paper_wind_shear", "--policies", "pd", "--seeds", *map(str, range(6)))
    cmd = [sys.executable, str(ROOT / "experiments" / "compare.py"), *args, "--workers", "2", "--no-progress",
           "--out", str(out)]  # fmt: skip
    spool = out.parent / "tmp"  # the sweep's temporary files (the vector workers' logs) go here
    spool.mkdir(exist_ok=True)
    env = dict(os.environ, PYTHONPATH=str(ROOT), TMPDIR=str(spool))
    proc = subprocess.Popen(cmd, cwd=out.parent, env=env, stderr=subprocess.PIPE, text=True, start_new_session=True)
    for line in proc.stderr:  # the sweep has started once it announces its runs
        if "runs:" in line:
            break
    deadline = time.monotonic() + 60.0
    while len(psutil.Process(proc.pid).children()) < workers and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(0.5)
    return proc


@pytest.mark.parametrize(
    ("how", "code"),
    [("group", 130), ("main", 130), ("sigterm", 143)],
    ids=["sigint-to-group", "sigint-to-main", "sigterm"],
)
def test_a_signal_stops_the_sweep_and_cleans_up(tmp_path, how, code) -> None:
    out = tmp_path / "out"
    proc = _start(out)
    workers = psutil.Process(proc.pid).children(recursive=True)
    assert workers, "the sweep started no worker processes"
    assert list(tmp_path.glob(".out.partial-*"))
    t0 = time.monotonic()
    if how == "group":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        os.kill(proc.pid, signal.SIGINT if how == "main" else signal.SIGTERM)
    rc = proc.wait(timeout=30)
    stop_s = time.monotonic() - t0
    rest = proc.stderr.read()
    assert rc == code, rest
    assert "pending runs cancelled" in rest
    gone, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive, f"workers still running: {alive}"
    assert not list(tmp_path.glob(".out.partial-*"))
    assert not out.exists()
    print(f"stopped {stop_s:.2f} s after the signal")


def test_workers_end_when_the_sweep_is_killed_and_the_next_run_removes_its_staging(tmp_path, capsys) -> None:
    out = tmp_path / "out"
    proc = _start(out)
    workers = psutil.Process(proc.pid).children(recursive=True)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    gone, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, "pool workers outlived their parent"
    stale = list(tmp_path.glob(".out.partial-*"))
    assert stale  # SIGKILL leaves its staging behind ...
    removed = remove_stale_staging(out)  # ... and the next run removes it, saying so in one line
    assert sorted(removed) == sorted(p.absolute() for p in stale)
    assert not list(tmp_path.glob(".out.partial-*"))
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "removed 1 stale staging folder(s) of dead processes" in err


def test_staging_of_a_live_process_is_kept(tmp_path) -> None:
    live = tmp_path / f".out.partial-{os.getppid()}"
    mine = tmp_path / f".out.partial-{os.getpid()}"
    for p in (live, mine):
        p.mkdir()
    assert remove_stale_staging(tmp_path / "out") == []
    assert live.is_dir() and mine.is_dir()


def test_ctrl_c_stops_a_vector_sweep_that_flies_one_batch_here_and_one_in_a_worker(tmp_path) -> None:
    """The 1 kHz batch flies in the main process and the 250 Hz one in a worker: SIGINT stops both at once."""
    out = tmp_path / "out"
    proc = _start(out, "--engine", "vector", "--scenarios", "paper_wind_shear", "--policies", "pd",
                  "adrc_paper_gains", "--seeds", "0", workers=1)  # fmt: skip
    time.sleep(1.5)  # both batches are flying (55 s of flight at 1 kHz: far from done)
    workers = psutil.Process(proc.pid).children(recursive=True)
    assert workers, "the sweep started no worker process"
    t0 = time.monotonic()
    os.kill(proc.pid, signal.SIGINT)
    rc = proc.wait(timeout=30)
    rest = proc.stderr.read()
    assert rc == 130, rest
    assert time.monotonic() - t0 < 10.0
    gone, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive, f"workers still running: {alive}"
    assert not list(tmp_path.glob(".out.partial-*"))
    assert not out.exists()
    assert not list((tmp_path / "tmp").glob("hexa_gym-sweep-*")), "the workers' log files were left behind"
