"""``udewalk push``: one push in the full-body dynamics (MuJoCo + inverse dynamics)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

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
    p.add_argument("--controller", choices=CONTROLLER_KINDS, default="ude-sfc")
    p.add_argument("--force", type=float, default=100.0, help="push magnitude [N]")
    p.add_argument(
        "--direction", type=float, default=0.0, help="push direction [deg]: 0 forward, 90 left"
    )
    p.add_argument("--duration", type=float, default=0.1, help="push duration [s]")
    p.add_argument("--body", default="trunk", help="body pushed (default: the trunk frame)")
    p.add_argument("--phase", choices=("standing", "walking"), default="standing")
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
        help="horizon after a standing push within which balance must be regained and held "
        "(else not_settled) [s]",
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
        help="let the inverse dynamics drive joints into their stops (standing runs)",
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
    add_strict_argument(p)
    p.set_defaults(func=run)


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
    from udewalk.experiments.push import PushSetup, run_push
    from udewalk.wholebody.id import InverseDynamicsGains

    setup = PushSetup(
        robot=args.robot,
        controller=args.controller,
        force=args.force,
        direction_deg=args.direction,
        duration=args.duration,
        body=args.body,
        phase=args.phase,
        start=args.start,
        recovery=args.recovery,
        hold_time=args.hold_time,
        steps=args.steps,
        settling_time=args.settling_time,
        filter_time_constant=args.filter_time_constant,
        anti_windup=not args.no_anti_windup,
        gains=InverseDynamicsGains(joint_limits=not args.no_joint_limits),
        stepping=args.stepping == "on",
        use_d_hat=args.step_d_hat == "on",
    )
    if args.find_max:
        return _find_max(setup, args)
    result = run_push(setup)
    summary = result.to_dict()
    strict_failed = _strict.apply(summary, args.strict)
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
            f"capture-point bound {result.bound.force:.1f} N; controller {t.controller_ms:.3f} "
            f"ms/tick, plant {t.plant_ms:.3f} ms/tick, real-time factor {t.real_time_factor:.2f}"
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
