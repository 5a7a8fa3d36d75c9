"""Run one push trial several times in one process and print each run's end time.

A trial that falls is chaotic: a difference in the last bit grows to milliseconds
of fall time. This shows whether repeats of one trial are bit for bit the same
(``--fresh``: a robot loaded for each run; run it under ``OMP_NUM_THREADS=1`` to take
the BLAS threads out).

Usage::

    python scripts/repeat_push.py --robot small_humanoid --force 20 --direction 0 --runs 3
"""

from __future__ import annotations

import argparse

from udewalk.experiments.push import PushSetup, run_push
from udewalk.robots import load_robot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="small_humanoid")
    parser.add_argument("--force", type=float, default=20.0)
    parser.add_argument("--direction", type=float, default=0.0)
    parser.add_argument("--phase", default="standing")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--fresh", action="store_true", help="load the robot for each run")
    args = parser.parse_args()
    setup = PushSetup(
        robot=args.robot,
        phase=args.phase,
        force=args.force,
        direction_deg=args.direction,
        duration=0.1,
        stepping=True,
    )
    robot = load_robot(args.robot)
    ends = []
    for _ in range(args.runs):
        result = run_push(setup, robot=load_robot(args.robot) if args.fresh else robot)
        ends.append(f"{result.outcome} at {result.t_end:.3f} s")
    print("; ".join(ends))


if __name__ == "__main__":
    main()
