"""``udewalk bench``: what a closed-loop tick costs against its native floor."""

from __future__ import annotations

import argparse
from typing import Any

from udewalk.io import dumps_strict


def register(sub: Any) -> None:
    """Add the ``bench`` subcommand."""
    p = sub.add_parser(
        "bench",
        help="time the MuJoCo and kinematic walks against their native floor",
        description=(
            "In one process: walk the robot in MuJoCo (inverse dynamics) and on the "
            "kinematic plant (inverse kinematics), timing every tick, the controller's "
            "share, and the native calls (mj_step, PlaCo's DynamicsSolver.solve: the "
            "floor); PlaCo's own walk loop (KinematicsSolver + WalkTasks) on the same "
            "plan; the start-up to the first tick; the memory of a 60 s walk's "
            "recorder; the peak resident size; mj_step under other MuJoCo settings. "
            "Prints the figures and their ratios, with the machine's load (timings on "
            "a loaded machine are not comparable)."
        ),
    )
    p.add_argument("--robot", default="talos", help="shipped robot or spec path (default: talos)")
    p.add_argument("--steps", type=int, default=10, help="steps of each walk (default: 10)")
    p.add_argument(
        "--step-length", type=float, default=0.15, help="step length [m] (default: 0.15)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the bench and print its figures."""
    from udewalk.errors import InvalidParameterError
    from udewalk.experiments.bench import run_bench

    if args.steps < 1:
        raise InvalidParameterError("steps", args.steps, "must be >= 1")
    figures = run_bench(args.robot, steps=args.steps, step_length=args.step_length)
    if args.json:
        print(dumps_strict(figures))
        return 0
    print(format_bench(figures))
    return 0


def format_bench(f: dict[str, Any]) -> str:
    """The bench's figures as a short text table."""
    mj, kin, r, m = f["mujoco_walk"], f["kinematic_walk"], f["ratios"], f["machine"]
    load = ", ".join(f"{x:.2f}" for x in m["load_before"])
    load_after = ", ".join(f"{x:.2f}" for x in m["load_after"])
    settings = mj["mujoco_settings"]
    lines = [
        f"udewalk bench: {f['robot']}, {f['steps']} steps of {f['step_length_m']} m; "
        f"{m['cpus']} CPUs, load {load} (before), {load_after} (after)",
        f"mujoco walk ({mj['ticks']} ticks, {mj['outcome']}): tick mean "
        f"{mj['tick_ms_mean']:.3f} ms, p99 {mj['tick_ms_p99']:.3f}, max {mj['tick_ms_max']:.3f}; "
        f"real-time factor {mj['real_time_factor']:.2f}",
        f"  controller tick mean {mj['controller_tick_ms_mean']:.3f} ms, "
        f"p99 {mj['controller_tick_ms_p99']:.3f}, max {mj['controller_tick_ms_max']:.3f}",
        f"  native floor {mj['floor_ms']:.3f} ms = mj_step {mj['sim_step_ms_mean']:.3f} + "
        f"QP solve {mj['qp_solve_ms_mean']:.3f} (median {mj['qp_solve_ms_median']:.3f}, "
        f"p99 {mj['qp_solve_ms_p99']:.3f}); tick / floor {r['mujoco_tick_over_floor']:.2f}",
        f"  medians: tick {mj['tick_ms_median']:.3f} ms, floor {mj['floor_ms_median']:.3f} = "
        f"mj_step {mj['sim_step_ms_median']:.3f} + QP {mj['qp_solve_ms_median']:.3f}; "
        f"tick / floor {r['mujoco_tick_median_over_floor_median']:.2f}",
        "  mj_step median [ms] replayed: "
        + ", ".join(
            f"{k.removesuffix('_mj_step_ms_median')} {v:.3f}"
            for k, v in settings.items()
            if k.endswith("_mj_step_ms_median")
        ),
        *_qp_lines(mj.get("qp_variants")),
        f"kinematic walk ({kin['ticks']} ticks, {kin['outcome']}): tick mean "
        f"{kin['tick_ms_mean']:.3f} ms, p99 {kin['tick_ms_p99']:.3f}; PlaCo's walk loop "
        f"{kin['placo_loop_tick_ms']:.3f} ms; ratio {r['kinematic_tick_over_placo_loop']:.2f}; "
        f"its own IK QP solve {kin['ik_solve_ms_mean']:.3f} ms (median "
        f"{kin['ik_solve_ms_median']:.3f})",
        f"start-up to the first tick {f['startup_s']:.3f} s (+ import {f['import_s']:.3f} s); "
        f"60 s recorder {f['recorder_mb_60s']:.1f} MB; peak RSS {f['peak_rss_mb']:.0f} MB",
    ]
    return "\n".join(lines)


def _qp_lines(variants: dict[str, Any] | None) -> list[str]:
    """The QP replayed under other settings: median solve, size, largest qdd change."""
    if not variants:
        return []
    lines = [
        f"  QP solve median [ms] replayed ({variants['samples']} ticks): "
        "variables/equalities/inequalities, max |qdd - as run|"
    ]
    for name, v in variants.items():
        if name == "samples":
            continue
        lines.append(
            f"    {name} {v['solve_ms_median']:.3f} ({v['variables']}/{v['equalities']}/"
            f"{v['inequalities']}, {v['qdd_max_abs_diff']:.1e})"
        )
    return lines
