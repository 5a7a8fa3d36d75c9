"""Walk a robot of your own: a spec file next to its URDF.

The URDF here is the small humanoid's (copied into a folder of yours); the spec
beside it is written from scratch, with a gait of its own (0.5 s single
supports, a 2.5 cm swing apex). The walk runs on the LIPM plant with the
whole-body IK, as ``udewalk walk --robot FOLDER/my_bot.toml --plant lipm`` does,
and prints the distance walked, the CoM tracking error and the swing apex
measured on the recorded joint motion.

Run: ``python examples/walk_own_robot.py [--folder DIR] [--steps N]``.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import numpy as np

from udewalk.experiments.walk import WalkConfig, run_walk
from udewalk.robots import load_robot, load_spec

SPEC = """\
name = "my_bot"
urdf = { file = "my_bot.urdf" }  # next to this file
# sole frames (sole centre, z up, x forward) and the trunk frame, in URDF links [m]
frames.left_foot = { parent = "left_foot_link", xyz = [0.01, 0.0, -0.035] }
frames.right_foot = { parent = "right_foot_link", xyz = [0.01, 0.0, -0.035] }
frames.trunk = { parent = "torso", xyz = [0.0, 0.0, 0.0] }

[foot]  # support rectangle [m] and what MuJoCo's feet are
length = 0.13
width = 0.07
collision = { shape = "box", size = [0.13, 0.07, 0.015], offset = [0.0, 0.0, 0.0075] }

[walking]
com_height = 0.35289  # [m] at the initial posture
max_step_length = 0.1  # [m]
single_support_duration = 0.5  # [s] a gait of its own (default 2.5 / omega = 0.47 s)
swing_height = 0.025  # [m] (default 6 % of com_height)

[initial_posture]  # [rad] bent knees, soles parallel to the torso; others at 0
left_hip_pitch_joint = -0.3
left_knee_joint = 0.6
left_ankle_pitch_joint = -0.3
right_hip_pitch_joint = -0.3
right_knee_joint = 0.6
right_ankle_pitch_joint = -0.3
left_shoulder_roll_joint = 0.15
left_elbow_joint = -0.4
right_shoulder_roll_joint = -0.15
right_elbow_joint = -0.4
"""


def write_robot(folder: Path) -> Path:
    """Put a URDF and its spec into ``folder``; returns the spec's path."""
    folder.mkdir(parents=True, exist_ok=True)
    urdf = load_spec("small_humanoid").urdf.file  # the shipped robot's URDF
    assert urdf is not None
    shutil.copy(urdf, folder / "my_bot.urdf")
    spec = folder / "my_bot.toml"
    spec.write_text(SPEC)
    return spec


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folder", type=Path, default=None, help="where to write the robot")
    parser.add_argument("--steps", type=int, default=4)
    args = parser.parse_args()
    folder = args.folder or Path(tempfile.mkdtemp(prefix="my_bot-"))
    spec = write_robot(folder)

    step_length = 0.06  # [m]
    config = WalkConfig(robot=str(spec), steps=args.steps, step_length=step_length, plant="lipm")
    result = run_walk(config, folder / "walk")  # summary, trajectory, plots, replay
    s = result.summary

    # The swing apex, measured: sole heights from the recorded joint motion.
    robot = load_robot(spec)
    q = np.asarray(result.data["q"])[::5]
    z = [robot.frame_placement("left_foot", qk).translation[2] for qk in q]
    print(f"robot={s['robot']} outcome={s['outcome']} files={folder / 'walk'}")
    print(
        f"distance_m={s['distance_m']:.4f} expected_m={(args.steps - 1) * step_length:.4f} "
        f"com_tracking_max_m={s['com_tracking_max_m']:.3e} "
        f"single_support_s={s['single_support_s']} "
        f"swing_apex_m={max(z) - min(z):.4f} swing_height_m={s['swing_height_m']}"
    )


if __name__ == "__main__":
    main()
