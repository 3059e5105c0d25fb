"""How good the comparison's first time estimate is: replay a finished sweep through its progress bar.

Usage::

    python experiments/progress_replay.py results              # the committed full sweep
    python experiments/progress_replay.py runs/<date-time>     # any finished compare.py output

It reads the per-run wall times (``timing.json``) and crash times (``summary.json``) of the sweep, queues the runs
as :func:`hexa_gym.evaluation.runner.run_sweep` does (longest :meth:`Job.cost` first, one lane per worker, each
run starting when a lane frees), feeds them to :class:`~hexa_gym.evaluation.runner.CostProgress` on that clock,
and prints its estimate of the time left after each of the first runs over the true time left, beside what a bar
counting runs would have said.
"""

from __future__ import annotations

import argparse
import heapq
import json
from pathlib import Path

import hexa_gym.evaluation.runner as runner
from hexa_gym.evaluation.runner import CostProgress, Job, _flown


def replay(folder: Path, first: int = 4) -> list[tuple[float, float, float | None, float]]:
    """``(t_s, true_left_s, estimate_s, count_bar_s)`` after each of the ``first`` runs to finish."""
    timing = json.loads((folder / "timing.json").read_text())
    summary = json.loads((folder / "summary.json").read_text())
    walls = timing["runs_wall_s"]
    entries = {f"{r['scenario']}__{r['policy']}__seed{r['seed']}": r for r in summary["runs"]}
    jobs = [Job(r["scenario"], r["policy"], r["seed"], summary["time_scale"]) for r in summary["runs"]]
    queue = sorted(jobs, key=lambda j: -j.cost())
    lanes = int(timing.get("workers", 2))
    heap, events, nxt = [], [], 0
    for _ in range(min(lanes, len(queue))):
        heapq.heappush(heap, (walls[queue[nxt].stem], nxt))
        nxt += 1
    while heap:
        t, k = heapq.heappop(heap)
        events.append((t, k))
        if nxt < len(queue):
            heapq.heappush(heap, (t + walls[queue[nxt].stem], nxt))
            nxt += 1
    total = events[-1][0]
    clock = iter([0.0] + [t for t, _ in events])
    real = runner.time.perf_counter
    runner.time.perf_counter = lambda: next(clock)
    try:
        bar = CostProgress(queue, lanes, enabled=False)
        out = []
        for i, (t, k) in enumerate(events[:first]):
            job = queue[k]
            bar.finish(k, "", _flown(job, entries[job.stem]), walls[job.stem])
            out.append((t, total - t, bar.eta_s, (len(queue) - i - 1) * t / (i + 1)))
        bar.close()
    finally:
        runner.time.perf_counter = real
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a finished compare.py output (timing.json, summary.json)")
    parser.add_argument("--runs", type=int, default=4, help="how many of the first runs to show (default 4)")
    args = parser.parse_args(argv)
    for t, left, eta, count in replay(args.folder, args.runs):
        shown = "?" if eta is None else f"{eta:.0f} s ({eta / left:.2f}x)"
        print(f"after {t:6.1f} s: true time left {left:6.0f} s; estimate {shown}; a run-counting bar "
              f"{count:.0f} s ({count / left:.2f}x)")  # fmt: skip


if __name__ == "__main__":
    main()
