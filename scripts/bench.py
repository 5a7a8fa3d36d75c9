"""Benchmarks of the CoM layer: per-tick controller cost and the paper reproduction.

Usage: ``python scripts/bench.py [--json]`` (``make bench``). Timings are medians over
repeats on this machine; they are measured here, never asserted in tests.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import tracemalloc

import numpy as np

from udewalk import ComController, LipmParameters
from udewalk.experiments.paper import reproduce


def _per_call_us(fn, n: int) -> dict[str, float]:
    samples = []
    for _ in range(n):
        t0 = time.perf_counter_ns()
        fn()
        samples.append((time.perf_counter_ns() - t0) / 1e3)
    samples.sort()
    return {
        "median_us": statistics.median(samples),
        "p95_us": samples[int(0.95 * len(samples))],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results: dict[str, object] = {}
    for kind in ("sfc", "ude-sfc"):
        ctrl = ComController.create(kind, LipmParameters(mass=90.3, com_height=0.87))
        c, v, z = np.array([0.01, 0.02]), np.array([0.1, -0.1]), np.zeros(2)
        results[f"com_controller_step_{kind}"] = _per_call_us(
            lambda ctrl=ctrl, c=c, v=v, z=z: ctrl.step(c, v, z, z, z), 20000
        )
    t0 = time.perf_counter()
    tracemalloc.start()
    reproduce("table2")
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    results["paper_reproduce_s"] = time.perf_counter() - t0
    results["paper_reproduce_peak_mib"] = peak / 2**20
    if args.json:
        print(json.dumps(results, indent=2))
        return
    for key, value in results.items():
        print(f"{key:40s} {value}")


if __name__ == "__main__":
    main()
