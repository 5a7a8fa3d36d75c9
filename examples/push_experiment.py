"""A push experiment from Python, with its plots: SFC against UDE+SFC in MuJoCo.

The small humanoid stands in MuJoCo, balanced through whole-body inverse
dynamics; a sustained 1 s lateral push of 1.5 N (Talos' 30 N scaled by mass)
acts on its trunk. Under the SFC the CoM settles at the offset ``F / (m k1)``
of eq. (9); the UDE+SFC estimates the push (``m d_hat``) and removes most of
the offset. Both runs are plotted (CoM offset, force estimate) into
``FOLDER/push_experiment.png``.

Run: ``python examples/push_experiment.py [--folder DIR]``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt  # noqa: E402

from udewalk.control import FeedbackGains  # noqa: E402
from udewalk.experiments.push import PushSetup, run_push  # noqa: E402
from udewalk.robots import load_robot  # noqa: E402

FORCE = 1.5  # [N], to the left (direction 90 deg)
SETTLING_TIME = 0.5  # [s] of the CoM error (the standing default)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folder", type=Path, default=None, help="where to write the plot")
    args = parser.parse_args()
    folder = args.folder or Path(tempfile.mkdtemp(prefix="push-"))
    folder.mkdir(parents=True, exist_ok=True)

    robot = load_robot("small_humanoid")
    fig, (ax_offset, ax_force) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for controller in ("sfc", "ude-sfc"):
        setup = PushSetup(
            robot="small_humanoid",
            controller=controller,
            force=FORCE,
            direction_deg=90.0,
            duration=1.0,
            start=0.2,
            settling_time=SETTLING_TIME,
        )
        result = run_push(setup, robot=robot, record=True)
        trace = result.trace
        assert trace is not None  # record=True keeps the time series
        ax_offset.plot(trace.t, 1e3 * (trace.p_world_com[:, 1] - trace.p_ref_com[:, 1]))
        ax_force.plot(trace.t, robot.mass * trace.d_hat[:, 1], label=controller)
        if controller == "ude-sfc":
            ax_force.plot(trace.t, trace.push_force[:, 1], "k--", label="push")
        print(
            f"{controller}: outcome={result.outcome} "
            f"offset_y_m={result.com_offset_under_push[1]:.4e} "
            f"force_estimate_y_n={result.force_estimate[1]:.4f} push_y_n={FORCE}"
        )
    k1 = FeedbackGains.from_settling_time(SETTLING_TIME).k1
    print(f"expected_sfc_offset_m={FORCE / (robot.mass * k1):.4e}")

    ax_offset.set_ylabel("CoM y - reference [mm]")
    ax_force.set_ylabel("lateral force [N]")
    ax_force.set_xlabel("t [s]")
    ax_force.legend()
    fig.suptitle(f"small_humanoid, {FORCE} N lateral push for 1 s (MuJoCo)")
    fig.tight_layout()
    path = folder / "push_experiment.png"
    fig.savefig(path, dpi=100)
    print(f"plot={path}")


if __name__ == "__main__":
    main()
