"""``udewalk walk``: walk a humanoid with SFC or UDE+SFC CoM control, pushes optional."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

from udewalk.cli import _strict
from udewalk.cli._progress import ProgressBar
from udewalk.cli._strict import add_strict_argument
from udewalk.control import CONTROLLER_KINDS
from udewalk.io import dumps_strict, write_json_atomic
from udewalk.viewers.base import Viewer

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from udewalk.viewers import LiveViewer


def register(subparsers: Any) -> None:
    """Add the ``walk`` subcommand."""
    from udewalk.experiments.walk import known_plants

    p = subparsers.add_parser(
        "walk",
        help="walk a humanoid along a PlaCo plan, CoM tracked by SFC or UDE+SFC",
        description=(
            "Plan footsteps and the CoM/ZMP with PlaCo, track the CoM with SFC or UDE+SFC "
            "on a plant (the LIPM, its CoM mapped to joints with whole-body IK; or MuJoCo, "
            "driven by whole-body inverse dynamics), pushes optional. "
            "Writes summary.json, trajectory.npz, plots and replay.html. Exit status: 0 "
            "when the walk completes, 1 when the robot fails (QP failure, IK divergence, fall; "
            "recorded in the summary), 2 on bad input."
        ),
    )
    p.add_argument(
        "--robot",
        default=None,
        help="robot name (see `udewalk robots`) or a spec file's path (my_bot.toml); "
        "required unless --config names one",
    )
    p.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="FILE.toml",
        help="walk file: robot, controller, steps, ..., [gait] (flags given replace its values)",
    )
    p.add_argument(
        "--controller",
        choices=CONTROLLER_KINDS,
        default=None,
        help="CoM controller: sfc (state feedback), ude-sfc (SFC plus the UDE's "
        "disturbance estimate), dcm-pi (default: ude-sfc)",
    )
    p.add_argument(
        "--steps",
        type=int,
        default=None,
        help="number of steps; the last brings the feet side by side, so N steps "
        "walk (N - 1) x --step-length (default: 10)",
    )
    p.add_argument(
        "--step-length",
        type=float,
        default=None,
        help="forward offset between footsteps [m] (default: 2/3 of the robot's limit)",
    )
    steer = p.add_argument_group(
        "velocity command (instead of --step-length: footsteps follow it within the "
        "robot's step limits and its fastest measured gait (walking.gait_by_speed); a "
        "clamped command is reported in the summary's warnings)"
    )
    steer.add_argument("--vx", type=float, default=None, metavar="M/S", help="forward [m/s]")
    steer.add_argument("--vy", type=float, default=None, metavar="M/S", help="left [m/s]")
    steer.add_argument(
        "--yaw-rate", type=float, default=None, metavar="RAD/S", help="turn, ccw [rad/s]"
    )
    steer.add_argument(
        "--command",
        type=Path,
        default=None,
        metavar="FILE.toml",
        help="a schedule of commands, each held until the next: [[command]] tables of "
        "t [s], vx, vy [m/s], yaw_rate [rad/s] (read at each step's lift-off)",
    )
    p.add_argument(
        "--push",
        action="append",
        default=[],
        metavar="SPEC",
        help='push "t=START,fx=FX,fy=FY,fz=FZ,duration=D,body=LINK": start [s], '
        "world-frame force [N] (missing components 0), duration [s] (default 0.1), "
        "body a URDF link (default: trunk; the LIPM plant pushes its CoM whatever "
        'the body), e.g. "t=2.0,fy=30,duration=0.2"; repeatable',
    )
    p.add_argument(
        "--plant",
        choices=known_plants(),
        default=None,
        help="lipm: the 3D-LIPM, joints from whole-body IK; mujoco: rigid bodies driven "
        "by whole-body inverse dynamics (default: lipm)",
    )
    p.add_argument(
        "--settling-time",
        type=float,
        default=None,
        help="CoM error settling time [s] (default: the robot's walk tuning)",
    )
    gait = p.add_argument_group("gait (default: the robot spec's [walking] table, then rules)")
    for flag, name, what in _GAIT_FLAGS:
        gait.add_argument(flag, dest=name, type=float, default=None, metavar="X", help=what)
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: out/walk-ROBOT-CONTROLLER)",
    )
    p.add_argument(
        "--meshcat",
        action="store_true",
        help="show the walk live in meshcat (in real time; the page stays up until Ctrl-C)",
    )
    p.add_argument(
        "--wait",
        action="store_true",
        help="with --meshcat: start the walk once a browser shows the page",
    )
    p.add_argument(
        "--zmq-url",
        default=None,
        metavar="URL",
        help="with --meshcat: draw in a running meshcat-server (its zmq_url, e.g. "
        "tcp://127.0.0.1:6000) instead of starting one (default: start one)",
    )
    from udewalk.cli.push import _stepping_flags

    _stepping_flags(p)
    p.add_argument("--no-replay", action="store_true", help="do not write replay.html")
    p.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    add_strict_argument(p)
    p.set_defaults(func=run)


#: Gait flags: flag, GaitOverrides field, help.
_GAIT_FLAGS = (
    ("--single-support", "single_support_duration", "single-support duration [s]"),
    ("--double-support", "double_support_duration", "double support between steps [s]"),
    ("--step-width", "feet_spacing", "lateral distance between the sole centres [m]"),
    ("--swing-height", "swing_height", "swing sole apex above the floor [m]"),
    ("--com-height", "com_height", "CoM height of the walk [m]"),
    ("--trunk-pitch", "trunk_pitch", "trunk pitch [rad]"),
)

#: Keys printed by the human-readable report, with their format.
_REPORT = (
    ("outcome", "{}"),
    ("distance_m", "{:.3f} m"),
    ("com_tracking_rms_m", "{:.3e} m"),
    ("com_tracking_max_m", "{:.3e} m"),
    ("ik_com_error_max_m", "{:.3e} m"),
    ("zmp_outside_support_s", "{:.3f} s"),
    ("zmp_clamped_s", "{:.3f} s"),
    ("joint_position_violations", "{}"),
    ("joint_velocity_violations", "{}"),
    ("d_hat_rms_error", "{:.4f} m/s^2"),
    ("wall_s", "{:.1f} s"),
    ("ik_ms_median", "{:.3f} ms"),
)
#: Keys added by the MuJoCo plant.
_REPORT_MUJOCO = (
    ("id_com_error_max_m", "{:.3e} m"),
    ("id_ms_median", "{:.3f} ms"),
    ("fell", "{}"),
    ("fall_time_s", "{:.3f} s"),
    ("torque_limit_violations", "{}"),
    ("max_torque_ratio", "{:.3f}"),
    ("friction_cone_violations", "{}"),
    ("max_friction_ratio", "{:.3f}"),
    ("push_force_rms_error_n", "{:.2f} N"),
    ("ctrl_ms_median", "{:.3f} ms"),
    ("plant_ms_median", "{:.3f} ms"),
    ("real_time_factor", "{:.2f}"),
)


class _RealTime(Viewer):
    """Wraps a live viewer so the run advances no faster than real time."""

    def __init__(self, viewer: LiveViewer) -> None:
        self.viewer = viewer
        self._start: float | None = None

    def show_footsteps(self, *args: Any) -> None:
        self.viewer.show_footsteps(*args)

    def show(
        self,
        t: float,
        q: NDArray[np.float64],
        *,
        p_world_com: NDArray[np.float64] | None = None,
        p_world_com_ref: NDArray[np.float64] | None = None,
    ) -> None:
        now = time.monotonic()
        if self._start is None:
            self._start = now - t
        delay = self._start + t - now
        if delay > 0.0:
            time.sleep(delay)
        self.viewer.show(t, q, p_world_com=p_world_com, p_world_com_ref=p_world_com_ref)

    def close(self) -> None:
        self.viewer.close()


def _interrupt_on_sigterm(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt  # so the run writes what it recorded, as on Ctrl-C


def _velocity(summary: dict[str, Any], which: str) -> str:
    """``vx, vy m/s, yaw rate rad/s`` of the summary's ``{which}_velocity_m_s`` keys."""
    vx, vy = summary[f"{which}_velocity_m_s"]
    return f"{vx:.3f}, {vy:.3f} m/s, {summary[f'{which}_yaw_rate_rad_s']:.3f} rad/s"


def _command(args: argparse.Namespace) -> Any:
    """The velocity command of ``--vx/--vy/--yaw-rate`` or ``--command`` (None: neither)."""
    from udewalk.errors import InvalidParameterError
    from udewalk.planning.steering import CommandSchedule, VelocityCommand

    constant = (args.vx, args.vy, args.yaw_rate)
    if args.command is not None:
        if any(v is not None for v in constant):
            raise InvalidParameterError(
                "command", str(args.command), "give --command or --vx/--vy/--yaw-rate, not both"
            )
        return CommandSchedule.from_toml(args.command)
    if all(v is None for v in constant):
        return None
    vx, vy, yaw_rate = (0.0 if v is None else v for v in constant)
    return VelocityCommand(vx=vx, vy=vy, yaw_rate=yaw_rate)


def run(args: argparse.Namespace) -> int:
    """Run the walk; exit 0 when it completes, 1 when the robot fails."""
    from udewalk.experiments.walk import load_walk_robot, run_walk
    from udewalk.experiments.walk_file import walk_config
    from udewalk.plants.push import Push
    from udewalk.robots.spec import GaitOverrides

    config = walk_config(
        args.config,
        command=_command(args),
        robot=args.robot,
        controller=args.controller,
        steps=args.steps,
        step_length=args.step_length,
        pushes=tuple(Push.parse(text) for text in args.push),
        plant=args.plant,
        settling_time=args.settling_time,
        gait=GaitOverrides(**{name: getattr(args, name) for _, name, _ in _GAIT_FLAGS}),
        write_plots=not args.no_plots,
        write_replay=not args.no_replay,
        stepping=args.stepping == "on",
        use_d_hat=args.step_d_hat == "on",
    )
    robot_name = Path(config.robot).stem  # a spec path's stem, or the name itself
    out = (
        args.out if args.out is not None else Path("out") / f"walk-{robot_name}-{config.controller}"
    )
    viewer: _RealTime | None = None
    if args.meshcat or args.wait or args.zmq_url is not None:
        from udewalk.viewers import LiveViewer

        robot = load_walk_robot(config.robot)
        viewer = _RealTime(LiveViewer(robot.model, robot.visual_model, zmq_url=args.zmq_url))
        sys.stderr.write(f"meshcat: {viewer.viewer.url} (the walk runs in real time)\n")
        if args.wait:
            sys.stderr.write("meshcat: waiting for a browser to open that page (Ctrl-C: quit)\n")
            try:
                viewer.viewer.wait_for_browser()
            except BaseException:
                viewer.close()
                raise
    progress = ProgressBar(f"walk {robot_name} {config.controller}", sys.stderr)
    previous = signal.signal(signal.SIGTERM, _interrupt_on_sigterm)
    try:
        result = run_walk(config, out, progress=progress, viewer=viewer)
    except BaseException:
        if viewer is not None:
            viewer.close()
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)
        progress.close()
    summary = result.summary
    strict_failed = _strict.apply(summary, args.strict)
    if (out / "summary.json").is_file():  # the run's own, written before the verdict
        write_json_atomic(out / "summary.json", summary)
    if args.json:
        print(dumps_strict(summary))
    else:
        print(f"udewalk walk: {summary['robot']}, {summary['controller']}, {summary['plant']}")
        report = _REPORT + (_REPORT_MUJOCO if summary["plant"] == "mujoco" else ())
        for key, fmt in report:
            value = summary.get(key)
            print(f"  {key:28s} {'-' if value is None else fmt.format(value)}")
        if summary.get("command") and summary.get("mean_velocity_m_s") is not None:
            print(f"  {'velocity (steady steps)':28s} {_velocity(summary, 'mean')}")
            print(f"  {'  commanded':28s} {_velocity(summary, 'commanded')}")
        for warning in summary.get("warnings") or ():
            print(f"  warning: {warning}")
        if summary.get("failure"):
            print(f"  failure: {summary['failure']['message']}")
        if summary["violations"]:
            print(f"  {_strict.note(summary['violations'], args.strict)}")
        print(f"  written to {out}")
    if viewer is not None:
        if viewer.viewer.server_process is not None:
            sys.stdout.flush()
            sys.stderr.write(
                f"meshcat: the walk is over; {viewer.viewer.url} stays up until Ctrl-C\n"
            )
            viewer.viewer.hold()
        viewer.close()
    return 0 if result.outcome == "completed" and not strict_failed else 1
