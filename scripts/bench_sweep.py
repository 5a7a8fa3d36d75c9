"""Benchmark of ``udewalk sweep``: trials per minute on 1 and 2 workers, and the per-trial overhead.

Runs the same grid (one robot, one direction, ``--trials`` forces) on a fresh
store with each worker count and prints, per count: the sweep's wall time
once the cluster is up and each worker has imported udewalk and loaded the
robot (costs paid once per worker, printed apart), trials per minute, the
summed trial time the workers report, and the overhead per trial,
``(wall * workers - sum of trial times) / trials`` (scheduling, transfer,
storing the row, idle tail), also as a fraction of the mean trial. A second
measurement runs ``--null-trials`` LIPM trials (a few ms each) on one worker:
what is left of their wall time beyond the trials is the cost of scheduling
and storing one trial.

Run it on a quiet machine (``uptime`` load below 1.5 on 2 cores)::

    python scripts/bench_sweep.py --robot small_humanoid --trials 24 --workers 1 2
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def _warm(robot: str) -> None:
    """Imports and the robot, once per worker process (what every sweep pays per worker)."""
    import udewalk.experiments.push  # noqa: F401
    from udewalk.experiments.push_search import _robot

    _robot(robot)


def _run(grid, workers: int, folder: Path, robot: str) -> dict[str, float]:
    from distributed import Client

    from udewalk.sweeps import ResultStore, local_cluster, run_sweep

    store = ResultStore(folder)
    t0 = time.perf_counter()
    with local_cluster(workers) as cluster:
        started = time.perf_counter()
        with Client(cluster) as client:
            client.run(_warm, robot)
        warm = time.perf_counter()
        run = run_sweep(grid.setups(), store, scheduler=cluster.scheduler_address)
    rows = store.rows()
    trial_s = sum(float(r["wall_s"]) for r in rows)
    processing = run.wall_s - run.setup_s
    n = len(rows)
    return {
        "workers": workers,
        "trials": n,
        "cluster_start_s": started - t0,
        "warm_up_s": warm - started,
        "wall_s": processing,
        "trials_per_min": 60.0 * n / processing,
        "trial_s_sum": trial_s,
        "trial_s_mean": trial_s / n,
        "overhead_per_trial_s": (processing * workers - trial_s) / n,
        "failed": run.trials_failed,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="small_humanoid")
    parser.add_argument("--controller", default="ude-sfc")
    parser.add_argument("--trials", type=int, default=24, help="MuJoCo trials per worker count")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--null-trials", type=int, default=200, help="LIPM trials (0: skip)")
    args = parser.parse_args()
    from udewalk.sweeps import SweepGrid

    print(f"load average: {os.getloadavg()[0]:.2f} (quiet below 1.5 on 2 cores)")
    grid = SweepGrid(
        robot=(args.robot,),
        controller=(args.controller,),
        direction_deg=(0.0,),
        force=tuple(float(f) for f in range(args.trials)),
    )
    results = []
    for workers in args.workers:
        with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
            r = _run(grid, workers, Path(tmp), args.robot)
        results.append(r)
        errors = f"; {r['failed']:.0f} errors" if r["failed"] else ""
        print(
            f"{workers} worker(s): {r['trials']} trials in {r['wall_s']:.1f} s "
            f"(before: {r['cluster_start_s']:.1f} s cluster start, {r['warm_up_s']:.1f} s imports "
            f"and robot per worker): {r['trials_per_min']:.1f} trials/min; "
            f"mean trial {r['trial_s_mean']:.2f} s, overhead {r['overhead_per_trial_s']:.3f} s "
            f"per trial ({100 * r['overhead_per_trial_s'] / r['trial_s_mean']:.1f} % of a trial)"
            f"{errors}"
        )
    if len(results) > 1:
        base = results[0]
        for r in results[1:]:
            print(
                f"speed-up {r['workers']} vs {base['workers']} worker(s): "
                f"{r['trials_per_min'] / base['trials_per_min']:.2f}x"
            )
    if args.null_trials:
        null = SweepGrid(
            robot=(args.robot,),
            plant=("lipm",),
            direction_deg=(0.0,),
            force=tuple(0.01 * k for k in range(args.null_trials)),
        )
        with tempfile.TemporaryDirectory(prefix="bench-sweep-null-") as tmp:
            r = _run(null, 1, Path(tmp), args.robot)
        per_trial = r["wall_s"] / r["trials"]
        print(
            f"scheduling + storing: {r['trials']} LIPM trials on 1 worker in {r['wall_s']:.2f} s: "
            f"{1e3 * per_trial:.1f} ms per trial, of which the trial "
            f"{1e3 * r['trial_s_mean']:.1f} ms"
            f" -> {1e3 * (per_trial - r['trial_s_mean']):.1f} ms scheduling and storing"
        )


if __name__ == "__main__":
    main()
