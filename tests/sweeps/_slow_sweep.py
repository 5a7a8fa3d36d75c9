"""A sweep whose trials take ``sleep`` seconds each (run as a script by test_resume)."""

import sys
import time

from udewalk.sweeps import ResultStore, SweepGrid, run_sweep, run_trial


def slow_trial(setup):
    time.sleep(float(sys.argv[3]))
    return run_trial(setup)


def main():
    store, n = sys.argv[1], int(sys.argv[2])
    grid = SweepGrid(
        robot=("small_humanoid",), plant=("lipm",), direction_deg=(0.0,),
        force=tuple(float(f) for f in range(n)),
    )  # fmt: skip
    run = run_sweep(grid.setups(), ResultStore(store), workers=2, trial=slow_trial)
    print(run.trials_run, run.trials_reused, flush=True)


if __name__ == "__main__":
    main()
