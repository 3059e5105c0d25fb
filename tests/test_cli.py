"""compare.py's command line: bad arguments refused before any run, whole outputs or none (issue 11 #16, #17)."""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexa_gym.evaluation.cli import COMPLETE, main

TINY = ["--quick", "--scenarios", "paper_smc_comparison", "--policies", "pd", "--seeds", "0", "--no-progress"]
"""One quick run (4 simulated s of PD)."""


@pytest.fixture
def no_sweep(monkeypatch):
    monkeypatch.setattr("hexa_gym.evaluation.comparison.run_sweep", lambda *a, **k: pytest.fail("simulated"))


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--seeds", "-1"], "--seeds must be integers >= 0, got -1"),
        (["--seeds", "0", "3", "0"], "--seeds must not repeat"),
        (["--scenarios", ""], "--scenarios got no names"),
        (["--scenarios", ",", " "], "--scenarios got no names"),
        (["--policies", ""], "--policies got no names"),
        (["--workers", "0"], "--workers must be >= 1"),
        (["--time-scale", "0"], "--time-scale must be a number in [0.05, 1]"),
        (["--time-scale", "nan"], "--time-scale must be a number in [0.05, 1]"),
        (["--quick", "--time-scale", "0.5"], "not allowed with argument"),
        (["--address", "127.0.0.1:notaport"], "must look like HOST:PORT"),
        (["--backend", "processes", "--address", "127.0.0.1:6379"], "--address joins a Ray cluster"),
    ],
)
def test_bad_arguments_exit_2_before_simulating(argv, match, tmp_path, capsys, no_sweep):
    if "--address" in argv and "processes" not in argv:
        pytest.importorskip("ray")
    with pytest.raises(SystemExit) as err:
        main([*argv, "--out", str(tmp_path / "out")])
    assert err.value.code == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_ray_backend_without_ray_names_the_extra(tmp_path, capsys, monkeypatch, no_sweep):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(SystemExit) as err:
        main([*TINY, "--backend", "ray", "--out", str(tmp_path / "out")])
    assert err.value.code == 2
    assert '".[ray]"' in capsys.readouterr().err


def test_unreachable_address_fails_fast(tmp_path, capsys):
    pytest.importorskip("ray")
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.perf_counter()
    assert main([*TINY, "--address", f"127.0.0.1:{port}", "--out", str(tmp_path / "out")]) == 1
    assert time.perf_counter() - t0 < 30.0
    assert f"no Ray cluster reachable at --address 127.0.0.1:{port}" in capsys.readouterr().err
    assert not (tmp_path / "out").exists() and list(tmp_path.iterdir()) == []  # no staging folder left


def test_an_address_where_ray_does_not_answer_fails_within_30_s(tmp_path):
    pytest.importorskip("ray")
    from hexa_gym.evaluation import ray_backend

    assert ray_backend.CONNECT_TIMEOUT_S + ray_backend.JOIN_TIMEOUT_S < 30.0
    # in a child process: the abandoned join thread must not outlive the test; a 3 s deadline keeps it short
    code = (
        "import sys; import hexa_gym.evaluation.ray_backend as rb; rb.JOIN_TIMEOUT_S = 3.0; "
        "from hexa_gym.evaluation.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    with socket.socket() as server:  # accepts TCP connections and never answers
        server.bind(("127.0.0.1", 0))
        server.listen()
        port = server.getsockname()[1]
        env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1]), "RAY_AUTH_MODE": "disabled"}
        t0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", code, *TINY, "--address", f"127.0.0.1:{port}", "--out", str(tmp_path / "out")],
            env=env, capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        wall = time.perf_counter() - t0
    assert done.returncode == 1, done.stderr[-2000:]
    assert f"could not join the Ray cluster at --address 127.0.0.1:{port}: TimeoutError: no answer within 3 s" in (
        done.stderr
    )
    assert wall < 30.0


def test_rerun_replaces_stale_output_whole(tmp_path):
    out = tmp_path / "out"
    assert main([*TINY, "--out", str(out)]) == 0
    stale = [out / "logs" / "old__pd__seed9.npz", out / "figures" / "fig_from_an_older_sweep.png"]
    for f in stale:
        f.write_bytes(b"stale")
    other_script = out / "sensing" / "eps_tradeoff.json"  # another script's folder inside results/
    other_script.parent.mkdir()
    other_script.write_text("{}")
    assert main([*TINY, "--out", str(out)]) == 0
    assert not any(f.exists() for f in stale)
    assert other_script.read_text() == "{}"
    assert (out / COMPLETE).is_file() and (out / "logs" / "paper_smc_comparison__pd__seed0.npz").is_file()
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no staging or old folder left


def test_out_with_foreign_files_is_refused(tmp_path, capsys, no_sweep):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    with pytest.raises(SystemExit) as err:
        main([*TINY, "--out", str(out)])
    assert err.value.code == 2
    assert "holds no compare.py output" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "keep me"


def test_interrupted_write_leaves_the_previous_output_untouched(tmp_path, monkeypatch):
    out = tmp_path / "out"
    assert main([*TINY, "--out", str(out)]) == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt  # Ctrl-C after summary.json and metrics.csv, before report.md

    monkeypatch.setattr("hexa_gym.evaluation.comparison.write_report", interrupted)
    assert main([*TINY, "--seeds", "1", "--out", str(out)]) == 130  # Ctrl-C: exit status 130, nothing published
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before  # still the first sweep, seed 0, whole
    assert json.loads((out / "summary.json").read_text())["runs"][0]["seed"] == 0
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_complete_marker_is_written_last(tmp_path):
    out = tmp_path / "out"
    assert main([*TINY, "--out", str(out)]) == 0
    files = [p for p in out.rglob("*") if p.is_file()]
    newest = max(files, key=lambda p: p.stat().st_mtime_ns)
    assert newest == out / COMPLETE
    assert "finished" in (out / COMPLETE).read_text() and "1 runs" in (out / COMPLETE).read_text()
    table = (out / "README_table.md").read_text()  # its links name the final folder, not the staging one
    assert ".partial" not in table and "out/report.md" in table


def test_without_out_a_sweep_writes_a_fresh_runs_folder_and_leaves_results_untouched(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "summary.json").write_text('{"committed": true}')
    assert main(TINY) == 0
    assert main(TINY) == 0  # a second sweep in the same second gets its own folder
    assert (tmp_path / "results" / "summary.json").read_text() == '{"committed": true}'
    made = sorted((tmp_path / "runs").iterdir())
    assert len(made) == 2 and all((d / COMPLETE).is_file() for d in made)
    assert re.fullmatch(r"\d{8}-\d{6}(-\d+)?", made[0].name), made[0].name


def test_a_lost_worker_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    from hexa_gym.evaluation import runner
    from hexa_gym.evaluation.runner import Job, run_sweep
    from hexa_gym.evaluation.scenario import QUICK_TIME_SCALE

    real = runner.process_map

    def one_lost(fn, jobs, workers):
        for k, outcome in real(fn, jobs, workers):
            yield k, (RuntimeError("worker died") if jobs[k].seed == 1 else outcome)

    monkeypatch.setattr(runner, "process_map", one_lost)
    jobs = [Job("paper_smc_comparison", "pd", s, QUICK_TIME_SCALE, str(tmp_path / "logs")) for s in (0, 1)]
    runs, walls = run_sweep(jobs, workers=1, progress=False)
    assert [r["seed"] for r in runs] == [0, 1]
    assert runs[0]["metrics"]["crashed"] is False
    lost = runs[1]
    assert lost["metrics"]["crashed"] is True and lost["metrics"]["crash_reason"] == "error"
    assert lost["error"] == "RuntimeError: worker died"
    assert (tmp_path / "logs" / "paper_smc_comparison__pd__seed1.npz").is_file()
