"""Whether PlaCo's ``WalkPatternGenerator.plan`` releases the GIL (the README's resume note).

A worker thread plans a Talos walk while the main thread runs a Python loop that
only takes time stamps: if PlaCo holds the GIL for the whole C++ call, the main
thread gets no iteration in while it runs. Prints the call's time alone and, for
five threaded calls, the main loop's iterations during the call and its largest
gap.

Usage::

    python scripts/placo_gil.py
"""

from __future__ import annotations

import threading
import time

import numpy as np

import udewalk.planning.placo_planner as placo_planner
from udewalk.experiments.walk_tuning import default_tuning
from udewalk.robots import load_robot
from udewalk.walking import WalkingConfig, WalkingController


def main() -> None:
    grabbed: dict[str, tuple] = {}
    generate = placo_planner._generate

    def keep_first(generator, supports, com, **kwargs):  # type: ignore[no-untyped-def]
        grabbed.setdefault("call", (generator, supports, com))
        return generate(generator, supports, com, **kwargs)

    placo_planner._generate = keep_first  # to get hold of the generator of a real plan
    robot = load_robot("talos")
    tuning = default_tuning(robot)
    WalkingController(
        robot,
        WalkingConfig(
            mode="dynamics",
            steps=6,
            step_length=0.2,
            gait=tuning.gait,
            settling_time=tuning.settling_time,
            dt=1e-3,
        ),
    )
    placo_planner._generate = generate
    generator, supports, com = grabbed["call"]

    def plan() -> None:
        generator.plan(supports, com, 0.0)

    plan()
    alone = []
    for _ in range(5):
        t0 = time.perf_counter()
        plan()
        alone.append(time.perf_counter() - t0)
    print(f"plan alone: median {np.median(alone) * 1e3:.1f} ms, {len(supports)} supports")
    for _ in range(5):
        done = threading.Event()
        span: dict[str, float] = {}

        def worker(span: dict[str, float], done: threading.Event) -> None:
            span["start"] = time.perf_counter()
            plan()
            span["end"] = time.perf_counter()
            done.set()

        thread = threading.Thread(target=worker, args=(span, done))
        stamps = []
        thread.start()
        while not done.is_set():
            stamps.append(time.perf_counter())
        thread.join()
        s = np.array(stamps)
        inside = s[(s > span["start"]) & (s < span["end"])]
        gaps = np.diff(np.concatenate([[span["start"]], inside, [span["end"]]]))
        print(
            f"in a thread: plan {(span['end'] - span['start']) * 1e3:.1f} ms; main-loop "
            f"iterations during it {inside.size}, largest gap {gaps.max() * 1e3:.1f} ms"
        )


if __name__ == "__main__":
    main()
