"""``udewalk push``: one push in the full-body dynamics (MuJoCo + inverse dynamics)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any, NamedTuple

from udewalk.cli import _strict
from udewalk.cli._strict import add_strict_argument
from udewalk.control import CONTROLLER_KINDS
from udewalk.io import dumps_strict


def register(subparsers: Any) -> None:
    """Add the ``push`` subcommand."""
    p = subparsers.add_parser(
        "push",
        help="push a standing humanoid in MuJoCo and report whether it recovers",
        description=(
            "Push a humanoid in MuJoCo, balanced by SFC or UDE+SFC through whole-body "
            "inverse dynamics; the outcome (recovered, fell, not_settled, qp_failed) comes from "
            "the simulated ground truth. --find-max tries every force of a grid (no "
            "monotonicity assumed), reports max_recovered_all_below, the first failure and "
            "every trial, and states the exact capture-point bound beside it."
        ),
    )
    p.add_argument(
        "--robot", default="talos", help="robot name or a spec file's path (default: talos)"
    )
    p.add_argument(
        "--controller",
        choices=CONTROLLER_KINDS,
        default="ude-sfc",
        help="CoM controller: sfc (state feedback), ude-sfc (SFC plus the UDE's "
        "disturbance estimate), dcm-pi",
    )
    p.add_argument(
        "--push",
        action="append",
        default=[],
        metavar="SPEC",
        help='the push, in the syntax of `udewalk walk --push`: "t=START,fx=FX,fy=FY,'
        'duration=D,body=LINK": start [s] (optional here, default as --start), world-frame '
        "horizontal force [N] (missing components 0; fz must be 0), duration [s] (default "
        '0.1), body a URDF link (default: trunk), e.g. "fy=120,duration=0.2"; with '
        "--find-max fx, fy give the direction only. Replaces --force, --direction, "
        "--duration, --body, --start",
    )
    p.add_argument("--force", type=float, default=None, help="push magnitude [N] (default: 100)")
    p.add_argument(
        "--direction",
        type=float,
        default=None,
        help="push direction [deg]: 0 forward, 90 left (default: 0)",
    )
    p.add_argument("--duration", type=float, default=None, help="push duration [s] (default: 0.1)")
    p.add_argument("--body", default=None, help="body pushed (default: the trunk frame)")
    p.add_argument(
        "--phase",
        choices=("standing", "walking"),
        default="standing",
        help="push the robot standing still, or during a walk of --steps steps in MuJoCo",
    )
    p.add_argument(
        "--start",
        type=float,
        default=None,
        help="push start [s] (default: 0.5 standing, mid second single support walking)",
    )
    p.add_argument(
        "--recovery",
        type=float,
        default=5.0,
        help="horizon within which balance must be regained and held (else not_settled), "
        "after a standing push's end, after a walking push's last step [s]",
    )
    p.add_argument(
        "--hold-time",
        type=float,
        default=1.0,
        help="how long balance must hold to count as recovered [s]",
    )
    p.add_argument("--steps", type=int, default=6, help="steps of a walking run")
    p.add_argument(
        "--settling-time",
        type=float,
        default=None,
        help="CoM error settling time [s] (2%% rule; default 0.5 standing, the walk's tuning)",
    )
    p.add_argument("--filter-time-constant", type=float, default=0.005, help="UDE tau [s]")
    p.add_argument(
        "--no-anti-windup",
        action="store_true",
        help="do not report the QP's achieved CoM acceleration to the UDE",
    )
    p.add_argument(
        "--no-joint-limits",
        action="store_true",
        help="let the inverse dynamics drive joints into their stops",
    )
    _stepping_flags(p)
    p.add_argument(
        "--find-max",
        action="store_true",
        help="try a grid of forces (0 to --max-force) and report max_recovered_all_below",
    )
    p.add_argument(
        "--resolution", type=float, default=10.0, help="force grid step of --find-max [N]"
    )
    p.add_argument(
        "--max-force",
        type=float,
        default=None,
        help="largest force of --find-max [N] (default 1.5x the exact capture-point bound)",
    )
    p.add_argument(
        "--jobs", type=int, default=None, help="parallel trials of --find-max (default: cores)"
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder: summary.json, trajectory.npz, plots, replay.html, as "
        "`udewalk walk --out` (default: none, print only; not with --find-max)",
    )
    p.add_argument("--no-replay", action="store_true", help="with --out: no replay.html")
    p.add_argument("--no-plots", action="store_true", help="with --out: no PNG plots")
    add_strict_argument(p)
    p.set_defaults(func=run)


#: The push of ``udewalk push`` when neither --push nor the polar flags say otherwise.
DEFAULT_FORCE = 100.0  # [N]
DEFAULT_DURATION = 0.1  # [s]
_POLAR_FLAGS = ("force", "direction", "duration", "body", "start")


class PushArguments(NamedTuple):
    """The push of a command line, in :class:`~udewalk.experiments.push.PushSetup`'s terms."""

    force: float  # [N]
    direction_deg: float  # [deg], 0 forward, 90 left
    duration: float  # [s]
    body: str
    start: float | None  # [s], None: the phase's default


def push_arguments(args: argparse.Namespace) -> PushArguments:
    """The push of ``--push SPEC`` or of ``--force/--direction/--duration/--body/--start``.

    Raises:
        InvalidParameterError: Both forms given, ``--push`` repeated, a bad
            spec, a vertical component, or (with ``--find-max``) no direction.
    """
    from udewalk.errors import InvalidParameterError

    if not args.push:
        return PushArguments(
            DEFAULT_FORCE if args.force is None else args.force,
            0.0 if args.direction is None else args.direction,
            DEFAULT_DURATION if args.duration is None else args.duration,
            "trunk" if args.body is None else args.body,
            args.start,
        )
    if len(args.push) > 1:
        raise InvalidParameterError(
            "push", args.push, "udewalk push applies one push; give --push once"
        )
    mixed = [f"--{name}" for name in _POLAR_FLAGS if getattr(args, name) is not None]
    if mixed:
        raise InvalidParameterError(
            "push",
            args.push[0],
            f"give the push either as --push or with {', '.join(mixed)}, not both",
        )
    from udewalk.plants.push import Push

    text = args.push[0]
    keys = {item.partition("=")[0].strip() for item in text.split(",")}
    push = Push.parse(text if "t" in keys else f"{text},t=0")  # t optional here
    fx, fy, fz = (float(f) for f in push.force_in_world)
    if fz != 0.0:
        raise InvalidParameterError(
            "push",
            text,
            "udewalk push applies horizontal pushes (fz=0); `udewalk walk "
            "--plant mujoco --push` takes a vertical component",
        )
    if args.find_max and fx == 0.0 and fy == 0.0:
        raise InvalidParameterError(
            "push", text, "--find-max takes the direction from fx, fy: give one of them"
        )
    return PushArguments(
        math.hypot(fx, fy),
        math.degrees(math.atan2(fy, fx)),
        push.duration,
        push.body,
        push.start if "t" in keys else None,
    )


def _stepping_flags(p: argparse.ArgumentParser) -> None:
    """``--stepping {on,off}`` and ``--step-d-hat {on,off}`` (also ``udewalk walk``'s)."""
    p.add_argument(
        "--stepping",
        choices=("on", "off"),
        default="on",
        help="reactive stepping: adjust the next footstep and its timing when the capture "
        "point runs away, step when standing (default on)",
    )
    p.add_argument(
        "--step-d-hat",
        choices=("on", "off"),
        default="off",
        help="the step adjuster predicts with the UDE estimate as a sustained force "
        "(default off: it over-predicts short pushes)",
    )


def run(args: argparse.Namespace) -> int:
    """Run the experiment; exit 0 when the robot recovered (or with --find-max), else 1."""
    from dataclasses import replace

    from udewalk.experiments.push import PushSetup, run_push
    from udewalk.walking import WALKING_GAINS
    from udewalk.wholebody.id import InverseDynamicsGains

    push = push_arguments(args)
    phase_gains = WALKING_GAINS if args.phase == "walking" else InverseDynamicsGains()
    setup = PushSetup(
        robot=args.robot,
        controller=args.controller,
        force=push.force,
        direction_deg=push.direction_deg,
        duration=push.duration,
        body=push.body,
        phase=args.phase,
        start=push.start,
        recovery=args.recovery,
        hold_time=args.hold_time,
        steps=args.steps,
        settling_time=args.settling_time,
        filter_time_constant=args.filter_time_constant,
        anti_windup=not args.no_anti_windup,
        gains=replace(phase_gains, joint_limits=False) if args.no_joint_limits else None,
        stepping=args.stepping == "on",
        use_d_hat=args.step_d_hat == "on",
    )
    if args.find_max:
        if args.out is not None:
            from udewalk.errors import InvalidParameterError

            raise InvalidParameterError(
                "out", str(args.out), "--find-max writes no folder (use --json for its trials)"
            )
        return _find_max(setup, args)
    from udewalk.cli._progress import ProgressBar

    progress = ProgressBar(f"push {setup.robot} {setup.controller}", sys.stderr)
    try:
        result = run_push(
            setup,
            out_dir=args.out,
            write_plots=not args.no_plots,
            write_replay=not args.no_replay,
            progress=progress,
        )
    finally:
        progress.close()
    if result.outcome == "interrupted":  # Ctrl-C / SIGTERM in the loop: exit 130, as walk
        raise KeyboardInterrupt
    summary = result.to_dict()
    strict_failed = _strict.apply(summary, args.strict)
    if args.out is not None:  # the folder's summary again, with the strict verdict
        from udewalk.io import write_json_atomic

        write_json_atomic(args.out / "summary.json", summary)
    if args.json:
        print(dumps_strict(summary))
    else:
        t = result.timing
        fall = f" at t={result.fall.t:.3f} s ({result.fall.reason})" if result.fall.fallen else ""
        if result.failure and result.outcome == "qp_failed":
            fall = f" at t={result.failure['t']:.3f} s: {result.failure['message']}"
        settle = (result.balance or {}).get("time_to_settle")
        if settle is not None:
            fall += f", settled {settle:.2f} s after the push"
        print(
            f"{setup.robot} {setup.controller}: {setup.force:g} N for {setup.duration:g} s at "
            f"{setup.direction_deg:g} deg on {setup.body}: {result.outcome}{fall}\n"
            f"max CoM deviation {1e3 * result.max_com_deviation:.1f} mm; "
            f"CoM offset under push {1e3 * result.com_offset_under_push[0]:.2f}, "
            f"{1e3 * result.com_offset_under_push[1]:.2f} mm; "
            f"m*d_hat {result.force_estimate[0]:.1f}, {result.force_estimate[1]:.1f} N\n"
            f"exact capture-point bound {result.bound.exact:.1f} N; "
            f"controller {t.controller_ms:.3f} ms/tick, plant {t.plant_ms:.3f} ms/tick, "
            f"real-time factor {t.real_time_factor:.2f}"
            + (
                ""
                if setup.phase == "standing"
                else f" (walking, push at {result.setup.push_start} s)"
            )
        )
        if result.stepping.get("enabled"):
            print(_stepping_line(result.stepping))
        if summary["violations"]:
            print(_strict.note(summary["violations"], args.strict))
        if args.out is not None:
            print(f"written to {args.out}")
    sys.stdout.flush()
    return 0 if result.recovered and not strict_failed else 1


def _stepping_line(stepping: dict[str, Any]) -> str:
    """One line per run: steps taken, each step planned vs landed, timing, QP status."""
    parts = [f"stepping: {stepping['steps_taken']} step(s) taken"]
    for step in stepping["steps"]:
        landed = step.get("landed")
        where = "not landed" if landed is None else f"landed ({landed[0]:.3f}, {landed[1]:.3f})"
        parts.append(
            f"{step['swing']} planned ({step['planned'][0]:.3f}, {step['planned'][1]:.3f}) "
            f"{where}, touchdown {step['timing_change_s']:+.3f} s vs nominal, "
            f"QP {step['qp_status']}{', clamped' if step['clamped'] else ''}"
        )
    ticks = stepping.get("recovery_tick_ms") or {}
    if ticks.get("ticks"):
        parts.append(
            f"controller tick during recovery p50 {ticks['p50_ms']:.3f} ms, "
            f"p99.9 {ticks['p999_ms']:.3f} ms, max {ticks['max_ms']:.3f} ms"
        )
    return "; ".join(parts)


def _find_max(setup: Any, args: argparse.Namespace) -> int:
    """``--find-max``: the force grid, its summary line or JSON; exit 0."""
    from udewalk._validation import MIN_FORCE_RESOLUTION
    from udewalk.errors import InvalidParameterError
    from udewalk.experiments.push_search import find_max_push_grid

    if not args.resolution >= MIN_FORCE_RESOLUTION:
        raise InvalidParameterError(
            "resolution", args.resolution, f"must be >= {MIN_FORCE_RESOLUTION:g} N"
        )
    from udewalk.cli._progress import TrialsBar

    bar = TrialsBar(f"push --find-max {setup.robot} {setup.controller}")
    try:
        found = find_max_push_grid(
            setup, step=args.resolution, upper=args.max_force, jobs=args.jobs, on_trial=bar
        )
    finally:
        bar.close()
    if args.json:
        print(dumps_strict(found.as_dict()))
        return 0
    search, bounds = found.search, found.bounds
    best = search.max_recovered_all_below
    first = search.first_failure
    ratio = found.ratio_to_exact_bound
    print(
        f"{setup.robot} {setup.controller}: {setup.duration:g} s push at "
        f"{setup.direction_deg:g} deg, {len(search.trials)} forces tried "
        f"({search.jobs} processes, {search.wall_s:.1f} s)\n"
        f"max_recovered_all_below "
        + ("none" if best is None else f"{best:.1f} N")
        + "; first failure "
        + ("none" if first is None else f"{first.force:.1f} N ({first.outcome})")
        + f"\nexact capture-point bound {bounds.exact:.1f} N, impulsive "
        f"{bounds.impulsive:.1f} N" + ("" if ratio is None else f" (ratio {ratio:.2f})")
    )
    return 0
