"""The figures of issue 14: faster and steered MuJoCo walks (UDE+SFC), with their checks.

Each figure is one MuJoCo walk of ten steps or more. For each the script prints
the outcome, the mean velocity over the steady steps (the first and the last
step excluded) beside the commanded one, the CoM tracking RMS, the joint
position / velocity / torque limit, friction-cone and CoP-outside-the-foot
counts, the multibody ZMP of the recorded MuJoCo motion (Pinocchio's centroidal
dynamics) against the soles in contact and against the planned support polygon,
the reactive-stepping steps and the largest torque and joint-velocity ratios
(with their joints). A figure is *feasible* (:func:`feasible`) when it completes
with every count zero, the multibody ZMP inside the soles in contact, and no
reactive step; a scheduled walk also gets each command segment's tracking.

Every walk is a velocity command (``WalkConfig.command``), so its gait timing is
the robot's ``[[walking.gait_by_speed]]`` row for the command's speed (the rows
were measured with this script's :func:`measure`, on straight walks of given
step lengths); a figure's ``gait`` overrides replace fields of that gait. Without
``udewalk.planning.VelocityCommand`` the figures are listed as pending.

Usage::

    python scripts/steer_figures.py --jobs 2 [--only talos-forward] [--out out/steer_figures]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Summary keys copied into a figure's result as they are.
SUMMARY_KEYS = (
    "outcome",
    "failure",
    "com_tracking_rms_m",
    "joint_position_violations",
    "joint_velocity_violations",
    "torque_limit_violations",
    "friction_cone_violations",
    "cop_outside_sole_ticks",
    "cop_min_margin_m",
    "max_torque_ratio",
    "max_torque_ratio_joint",
    "max_joint_velocity_ratio",
    "max_joint_velocity_joint",
    "max_friction_ratio",
    "max_foot_yaw_error_rad",
    "max_foot_yaw_slip_rad",
    "mean_velocity_m_s",
    "commanded_velocity_m_s",
    "mean_yaw_rate_rad_s",
    "commanded_yaw_rate_rad_s",
    "warnings",
    "command_segments",
)

#: Counts that must be zero for a feasible walk.
COUNTS = (
    "joint_position_violations",
    "joint_velocity_violations",
    "torque_limit_violations",
    "friction_cone_violations",
    "cop_contact_outside_ticks",
)


@dataclass(frozen=True)
class WalkFigure:
    """One MuJoCo walk of the figures.

    Attributes:
        name: Short name (``talos-forward``).
        robot: Robot name.
        steps: Number of steps.
        step_length: Forward offset between footsteps [m] (straight walks).
        gait: Gait overrides (:class:`~udewalk.robots.spec.GaitOverrides` fields).
        command: ``vx``, ``vy``, ``yaw_rate`` of a constant velocity command (None:
            a straight walk of ``step_length``).
        schedule: A command schedule instead of ``command``: ``[[command]]`` rows
            of a command file (``t``, ``vx``, ``vy``, ``yaw_rate``).
    """

    name: str
    robot: str
    steps: int = 12
    step_length: float | None = None
    gait: dict[str, float] = field(default_factory=dict)
    command: dict[str, float] | None = None
    schedule: tuple[dict[str, float], ...] | None = None

    @property
    def steered(self) -> bool:
        """Whether the walk needs velocity commands."""
        return self.command is not None or self.schedule is not None


def steering_available() -> bool:
    """Whether ``udewalk.planning`` has velocity commands."""
    import udewalk.planning as planning

    return hasattr(planning, "VelocityCommand")


def steady_velocity(t: Any, com: Any, reference: Any) -> list[float] | None:
    """Mean horizontal CoM velocity over the steady steps [m/s], world frame.

    From the start of the second single support to the start of the last one:
    whole step periods, the first and the last step excluded. None when the
    walk has fewer than three single supports or stopped before that window.
    """
    import numpy as np

    singles = [phase for phase in reference.phases if not phase.is_double]
    if len(singles) < 3:
        return None
    t_a, t_b = singles[1].t_start, singles[-1].t_start
    t = np.asarray(t)
    if t[-1] < t_b:
        return None
    i_a, i_b = int(np.searchsorted(t, t_a)), int(np.searchsorted(t, t_b))
    com = np.asarray(com)
    return [float(x) for x in (com[i_b, :2] - com[i_a, :2]) / (t[i_b] - t[i_a])]


def sole_contact_points(foot: Any) -> Any:
    """Where a sole can push on the floor, in the sole frame [m], shape (k, 2): the
    centres of its collision spheres (G1's reach 5 mm past its spec rectangle at
    the toe), else the corners of its spec rectangle (box feet)."""
    import numpy as np

    centers = getattr(foot.collision, "centers", None)
    if centers is not None:
        return np.asarray(centers, dtype=float)[:, :2]
    half = np.array([foot.length, foot.width]) / 2.0
    signs = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    return signs * half + np.asarray(foot.offset, dtype=float)


#: Foot tilt [rad] up to which a sphere foot's contact point counts as its centre.
SPHERE_TILT = 0.01


def cop_contact_metrics(foot: Any, cop_in_sole: Any) -> dict[str, Any]:
    """The measured CoP of each loaded foot against its :func:`sole_contact_points`
    hull (the summary's ``cop_*`` use the spec rectangle, which G1's toe spheres
    reach 5 mm past): ticks outside and the smallest margin [m].

    Outside means by more than the summary's 1e-6 m, plus for sphere feet
    ``radius * SPHERE_TILT`` (a sphere tilted by ``theta`` touches the floor
    ``radius * sin(theta)`` from below its centre: G1's 5 mm spheres at 0.01 rad,
    0.05 mm).
    """
    import numpy as np

    from udewalk.metrics.walk_metrics import COP_TOLERANCE
    from udewalk.planning.support_polygon import SupportPolygon, convex_hull

    hull = SupportPolygon(convex_hull(sole_contact_points(foot)))
    tolerance = COP_TOLERANCE + getattr(foot.collision, "radius", 0.0) * SPHERE_TILT
    cop = np.asarray(cop_in_sole, dtype=float).reshape(-1, 2)
    loaded = np.all(np.isfinite(cop), axis=1)
    if not np.any(loaded):
        return {"cop_contact_outside_ticks": 0, "cop_contact_min_margin_m": None}
    margins = hull.margins(cop[loaded])
    return {
        "cop_contact_outside_ticks": int(np.count_nonzero(margins < -tolerance)),
        "cop_contact_min_margin_m": float(np.min(margins)),
    }


def contact_zmp_metrics(robot: Any, data: dict[str, Any], dt: float) -> dict[str, Any]:
    """The multibody ZMP of the recorded motion against the soles actually in contact.

    The planned polygon (``zmp_multibody_*``) switches at the planned instants; a
    foot that lands a few milliseconds early pulls the ZMP towards it while the
    plan still says single support. Here each sample takes the hull of the soles
    (:func:`sole_contact_points`) MuJoCo has in contact within the sample's
    difference stencil, so what is left outside is the motion's; samples with no
    sole in contact are counted apart (``zmp_contact_no_contact_ticks``).
    """
    import numpy as np

    from udewalk.metrics.multibody_zmp import (
        DEFAULT_STENCIL,
        finite_difference_motion,
        multibody_zmp,
    )
    from udewalk.metrics.multibody_zmp import ZMP_MULTIBODY_TOLERANCE as ZMP_TOLERANCE
    from udewalk.planning.support_polygon import SupportPolygon, convex_hull

    t, q = np.asarray(data["t"]), np.asarray(data["q"])
    stride = max(1, round(DEFAULT_STENCIL / dt))
    keys = ("zmp_contact_outside_s", "zmp_contact_min_margin_m", "zmp_contact_t_worst_s")
    if len(t) < 2 * stride + 1 or not np.all(np.isfinite(q)):
        return dict.fromkeys(keys)
    motion = finite_difference_motion(robot.model, q, dt, stride)
    zmp = multibody_zmp(robot.model, motion.q, motion.v, motion.a, 0.0)
    corners = sole_contact_points(robot.spec.foot)
    # A sample's acceleration spans [k - stride, k + stride]: a sole in contact
    # anywhere in that window supports it (a touchdown's impact, differenced,
    # reaches back one stencil before the contact starts).
    touching = np.asarray(data["feet_in_contact"], dtype=bool)
    padded = np.pad(touching, ((stride, stride), (0, 0)))
    window = np.lib.stride_tricks.sliding_window_view(padded, 2 * stride + 1, axis=0)
    in_window: Any = window.any(axis=-1)  # (n, 2)
    margins = np.full(len(t), np.nan)  # NaN: no sole in contact (not a ZMP margin)
    for k, (soles, contact) in enumerate(zip(data["T_world_soles"], in_window, strict=True)):
        if np.any(contact):
            points = [
                corners @ T[:2, :2].T + T[:2, 3] for T, on in zip(soles, contact, strict=True) if on
            ]
            margins[k] = SupportPolygon(convex_hull(np.concatenate(points))).margin(zmp[k])
    loaded = np.isfinite(margins)
    if not np.any(loaded):
        return dict.fromkeys(keys) | {"zmp_contact_no_contact_ticks": len(t)}
    worst = int(np.nanargmin(margins))
    return {
        "zmp_contact_outside_s": float(np.count_nonzero(margins[loaded] < -ZMP_TOLERANCE) * dt),
        "zmp_contact_min_margin_m": float(margins[worst]),
        "zmp_contact_t_worst_s": float(t[worst]),
        "zmp_contact_no_contact_ticks": int(np.count_nonzero(~loaded)),
    }


def segment_tracking(
    t: Any, com: Any, T_world_soles: Any, schedule: Any, t_end: float, lag: float
) -> list[dict[str, Any]]:
    """Per command segment: the mean CoM velocity in the heading frame and the mean
    yaw rate of the heading (the mean yaw of the two soles), beside the command.

    A command takes effect at the next step boundary and the CoM needs about a step
    to reach it, so each segment is measured from ``lag`` [s] after its start
    (one step period) to the next segment's start (or ``t_end``).
    """
    import numpy as np

    t = np.asarray(t)
    com = np.asarray(com)[:, :2]
    R = np.asarray(T_world_soles)[:, :, :2, :2]
    heading = np.unwrap(np.angle(np.exp(1j * np.arctan2(R[..., 1, 0], R[..., 0, 0])).sum(axis=1)))
    v_world = np.gradient(com, t, axis=0)
    c, s_ = np.cos(heading), np.sin(heading)
    v_heading = np.stack(
        [c * v_world[:, 0] + s_ * v_world[:, 1], -s_ * v_world[:, 0] + c * v_world[:, 1]], axis=1
    )
    ends = list(schedule.times[1:]) + [t_end]
    rows = []
    for start, end, command in zip(schedule.times, ends, schedule.commands, strict=True):
        mask = (t >= start + lag) & (t < end)
        if np.count_nonzero(mask) < 2:
            rows.append({"t": [start, end], "command": command.as_dict(), "measured": None})
            continue
        i, j = np.flatnonzero(mask)[[0, -1]]
        rows.append(
            {
                "t": [float(start), float(end)],
                "window": [float(t[i]), float(t[j])],
                "command": command.as_dict(),
                "mean_velocity_m_s": [float(x) for x in v_heading[mask].mean(axis=0)],
                "mean_yaw_rate_rad_s": float((heading[j] - heading[i]) / (t[j] - t[i])),
            }
        )
    return rows


def measure(figure: WalkFigure, out_dir: Path | None = None) -> dict[str, Any]:
    """Run ``figure``'s walk in MuJoCo with UDE+SFC; its result (JSON-ready).

    ``out_dir`` (optional) keeps the walk's summary.json and trajectory.npz.
    """
    from udewalk.experiments.walk import WalkConfig, load_walk_robot, run_walk
    from udewalk.metrics.multibody_zmp import kinematic_walk_zmp_metrics
    from udewalk.robots.spec import GaitOverrides

    extra: dict[str, Any] = {}
    if figure.steered:
        if not steering_available():
            return {"name": figure.name, "outcome": "pending", "reason": "no velocity commands"}
        extra = _command_fields(figure)
    else:
        extra = {"step_length": figure.step_length}
    config = WalkConfig(
        robot=figure.robot,
        controller="ude-sfc",
        plant="mujoco",
        steps=figure.steps,
        gait=GaitOverrides(**figure.gait),
        write_plots=False,
        write_replay=False,
        **extra,
    )
    wall = time.perf_counter()
    result = run_walk(config, out_dir)
    wall = time.perf_counter() - wall
    summary, data, reference = result.summary, result.data, result.reference
    out: dict[str, Any] = {"name": figure.name, "figure": dataclasses.asdict(figure)}
    out.update({key: summary.get(key) for key in SUMMARY_KEYS})
    phases = reference.phases
    singles = [p for p in phases if not p.is_double]
    doubles = [p for p in phases[1:-1] if p.is_double]
    out["single_support_s"] = summary.get("single_support_s")
    out["double_support_s"] = summary.get("double_support_s")
    out["step_length_m"] = summary.get("step_length_m")
    out["feet_spacing_m"] = summary.get("feet_spacing_m")
    out["swing_height_m"] = summary.get("swing_height_m")
    out["com_height_m"] = summary.get("com_height_m")
    out["step_period_s"] = (
        singles[1].duration + doubles[1].duration if len(singles) > 1 and len(doubles) > 1 else None
    )
    out["steady_velocity_m_s"] = steady_velocity(data["t"], data["com"], reference)
    robot = load_walk_robot(figure.robot)
    out.update(kinematic_walk_zmp_metrics(robot.model, data["t"], data["q"], reference, config.dt))
    t_worst = out.get("zmp_multibody_t_worst_s")
    if t_worst is not None:  # where the worst ZMP margin falls in the plan
        phase = reference.phase_at(t_worst)
        out["zmp_multibody_worst_phase"] = {
            "stance": str(phase.stance),
            "double": phase.is_double,
            "since_start_s": round(t_worst - phase.t_start, 4),
            "duration_s": round(phase.duration, 4),
        }
    out.update(contact_zmp_metrics(robot, data, config.dt))
    if "cop_in_sole" in data:
        out.update(cop_contact_metrics(robot.spec.foot, data["cop_in_sole"]))
    if figure.schedule is not None:
        from udewalk.planning import CommandSchedule

        period = (summary.get("single_support_s") or 0.0) + (summary.get("double_support_s") or 0.0)
        out["segments"] = segment_tracking(
            data["t"],
            data["com"],
            data["T_world_soles"],
            CommandSchedule.of(config.command),
            float(data["t"][-1]),
            period,
        )
    stepping = summary.get("stepping") or {}
    out["stepping_steps"] = stepping.get("steps_taken")
    out["stepping_adjustments"] = stepping.get("adjustments")
    out["duration_s"] = summary.get("duration_s")
    out["wall_s"] = round(wall, 1)
    out["feasible"] = feasible(out)
    return out


def feasible(result: dict[str, Any]) -> bool:
    """Completed, every count zero, no reactive step, and the multibody ZMP inside the
    soles in contact at every sample (the planned polygon's figure is reported
    beside it: early touchdowns put it outside for a few tens of milliseconds)."""
    return (
        result.get("outcome") == "completed"
        and all(result.get(key) == 0 for key in COUNTS)
        and result.get("zmp_contact_outside_s") == 0.0
        and not result.get("stepping_steps")
        and not result.get("stepping_adjustments")
    )


def _command_fields(figure: WalkFigure) -> dict[str, Any]:
    """The WalkConfig fields of a steered figure: its command (no step length)."""
    from udewalk.planning import CommandSchedule, VelocityCommand

    if figure.schedule is not None:
        return {"command": CommandSchedule.from_mapping({"command": list(figure.schedule)})}
    return {"command": VelocityCommand(**(figure.command or {}))}


def _run_one(figure: WalkFigure, out: Path | None = None) -> dict[str, Any]:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        return measure(figure, None if out is None else out / figure.name)
    except Exception as exc:  # a figure that cannot run is reported, not fatal
        return {"name": figure.name, "outcome": "error", "failure": f"{type(exc).__name__}: {exc}"}


#: The straight walks: a forward velocity command, the gait timing of the robot's
#: ``[[walking.gait_by_speed]]`` row for it (measured with :func:`measure`).
STRAIGHT_FIGURES: tuple[WalkFigure, ...] = (
    WalkFigure("talos-forward", "talos", 12, command={"vx": 0.3}),
    # G1's fastest row (0.44 / 0.11 s, 25 mm apex, CoM at 0.62 m), walked 12 and 20 steps;
    # a command between two rows takes the faster one's timing; a faster one is clamped
    WalkFigure("g1-forward", "g1", 12, command={"vx": 0.5}),
    WalkFigure("g1-forward-20", "g1", 20, command={"vx": 0.5}),
    WalkFigure("g1-forward-0.45", "g1", 12, command={"vx": 0.45}),
    WalkFigure("g1-forward-0.4", "g1", 12, command={"vx": 0.4}),
    WalkFigure("g1-forward-0.6", "g1", 12, command={"vx": 0.6}),
    # the fastest row at the spec's CoM height (0.674 m)
    WalkFigure("g1-forward-spec-com", "g1", 12, command={"vx": 0.24}),
    WalkFigure("small_humanoid-forward", "small_humanoid", 12, command={"vx": 0.13}),
)

#: Talos steered: turning in place, a circle, side steps, and a schedule of
#: forward, turn, side step and stop (each segment's tracking in ``segments``).
STEERED_FIGURES: tuple[WalkFigure, ...] = (
    WalkFigure("talos-turn-in-place", "talos", 12, command={"yaw_rate": 0.3}),
    WalkFigure("talos-circle", "talos", 12, command={"vx": 0.2, "yaw_rate": 0.2}),
    # 0.25 m and 0.3 rad a step: the swing foot would hit the stance foot; the steps are
    # scaled down together into the swing envelope (a warning)
    WalkFigure("talos-fast-turn", "talos", 12, command={"vx": 0.25, "yaw_rate": 0.3}),
    # G1's 5 cm lateral steps clamped to its 2.5 cm limit (a warning)
    WalkFigure("g1-side-step", "g1", 12, command={"vy": 0.05}),
    # 0.1 m/s: 0.1 m lateral steps, Talos' spec limit (walking.max_lateral_step)
    WalkFigure("talos-side-step", "talos", 12, command={"vy": 0.1}),
    WalkFigure(
        "talos-schedule",
        "talos",
        24,
        schedule=(
            {"t": 0.0, "vx": 0.2},
            {"t": 7.0, "yaw_rate": 0.3},
            {"t": 13.0, "vy": 0.1},
            {"t": 19.0},
        ),
    ),
    # two speeds: each segment walks its own gait_by_speed row (0.2 m/s: 0.7 / 0.3 s
    # steps; 0.3 m/s: 0.6 / 0.2 s), the CoM and swing references continuous across
    WalkFigure(
        "talos-schedule-speeds",
        "talos",
        20,
        schedule=({"t": 0.0, "vx": 0.2}, {"t": 6.0, "vx": 0.3}, {"t": 12.0, "vx": 0.2}),
    ),
)

FIGURES = STRAIGHT_FIGURES + STEERED_FIGURES


def line(r: dict[str, Any]) -> str:
    """One printed line of a figure's result."""
    if r.get("outcome") in ("pending", "error"):
        return f"{r['name']}: {r['outcome']} ({r.get('reason') or r.get('failure')})"

    def num(key: str, fmt: str = ".3f") -> str:
        value = r.get(key)
        return "null" if value is None else format(value, fmt)

    def vec(key: str) -> str:
        value = r.get(key)
        return "null" if value is None else str([round(x, 3) for x in value])

    counts = "/".join(str(r.get(k)) for k in COUNTS)
    margin = r.get("zmp_multibody_min_margin_m")
    contact = r.get("zmp_contact_min_margin_m")
    text = (
        f"{r['name']}: {r['outcome']}, feasible {r['feasible']}; "
        f"mean velocity {vec('mean_velocity_m_s')} m/s (command "
        f"{vec('commanded_velocity_m_s')}), yaw rate {num('mean_yaw_rate_rad_s')} rad/s "
        f"(command {num('commanded_yaw_rate_rad_s')}); "
        f"CoM RMS {1e3 * (r.get('com_tracking_rms_m') or math.nan):.3f} mm; "
        f"pos/vel/torque/friction/cop counts {counts} "
        f"(cop past the spec rectangle {r.get('cop_outside_sole_ticks')}); "
        f"zmp_mb planned: outside {num('zmp_multibody_outside_s')} s, "
        f"margin {'null' if margin is None else f'{1e3 * margin:.1f}'} mm, "
        f"in contact: outside {num('zmp_contact_outside_s')} s, "
        f"margin {'null' if contact is None else f'{1e3 * contact:.1f}'} mm; "
        f"torque {num('max_torque_ratio', '.2f')} ({r.get('max_torque_ratio_joint')}), "
        f"velocity {num('max_joint_velocity_ratio', '.2f')} ({r.get('max_joint_velocity_joint')}); "
        f"foot yaw vs plan {num('max_foot_yaw_error_rad')} rad, "
        f"slip {num('max_foot_yaw_slip_rad')} rad; "
        f"reactive steps/adjustments {r.get('stepping_steps')}/{r.get('stepping_adjustments')}"
        + "".join(f"; warning: {w}" for w in r.get("warnings") or [])
    )
    for segment in r.get("segments") or []:
        command = segment["command"]
        v = segment.get("mean_velocity_m_s")
        text += (
            f"\n    segment t {segment['t'][0]:g}-{segment['t'][1]:g} s, command "
            f"vx {command['vx']:g} vy {command['vy']:g} yaw_rate {command['yaw_rate']:g}: "
            + (
                "too short to measure"
                if v is None
                else f"mean velocity [{v[0]:.3f}, {v[1]:.3f}] m/s, "
                f"yaw rate {segment['mean_yaw_rate_rad_s']:.3f} rad/s"
            )
        )
    return text


def _command_text(figure: dict[str, Any]) -> str:
    if figure.get("schedule"):
        return "schedule (below)"
    command = figure.get("command") or {}
    return ", ".join(f"{k} {v:g}" for k, v in command.items()) or "none"


def markdown_table(results: Sequence[dict[str, Any]]) -> str:
    """The README's table of the figures (one row each), then each schedule's segments."""

    def mm(value: float | None) -> str:
        return "null" if value is None else f"{1e3 * value:.1f}"

    def vec(value: Sequence[float] | None) -> str:
        return "null" if value is None else "[" + ", ".join(f"{x:.3f}" for x in value) + "]"

    def num(value: float | None, fmt: str = ".3f") -> str:
        return "null" if value is None else format(value, fmt)

    lines = [
        "| figure | command | outcome | mean velocity [m/s] vs commanded | yaw rate [rad/s] "
        "vs commanded | CoM RMS [mm] | violations | multibody ZMP to the soles in contact, "
        "min [mm] (time outside) | to the planned polygon, min [mm] (time outside) | max "
        "torque ratio | max velocity ratio | foot yaw vs plan / slip [rad] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in results:
        if r.get("outcome") in ("pending", "error"):
            lines.append(f"| {r['name']} | | {r['outcome']} |" + " |" * 9)
            continue
        outcome = r["outcome"] + (", clamped" if r.get("warnings") else "")
        counts = " / ".join(str(r.get(k)) for k in COUNTS)
        lines.append(
            f"| {r['name']} | {_command_text(r['figure'])} | {outcome} | "
            f"{vec(r.get('mean_velocity_m_s'))} vs {vec(r.get('commanded_velocity_m_s'))} | "
            f"{num(r.get('mean_yaw_rate_rad_s'))} vs {num(r.get('commanded_yaw_rate_rad_s'))} | "
            f"{num(1e3 * r['com_tracking_rms_m'] if r.get('com_tracking_rms_m') else None)} | "
            f"{counts} | {mm(r.get('zmp_contact_min_margin_m'))} "
            f"({num(r.get('zmp_contact_outside_s'))} s) | "
            f"{mm(r.get('zmp_multibody_min_margin_m'))} "
            f"({num(r.get('zmp_multibody_outside_s'))} s) | "
            f"{num(r.get('max_torque_ratio'), '.2f')} {r.get('max_torque_ratio_joint')} | "
            f"{num(r.get('max_joint_velocity_ratio'), '.2f')} "
            f"{r.get('max_joint_velocity_joint')} | "
            f"{num(r.get('max_foot_yaw_error_rad'))} / {num(r.get('max_foot_yaw_slip_rad'))} |"
        )
    for r in results:
        if not r.get("segments"):
            continue
        lines += [
            "",
            f"{r['name']}, each segment from one step period after its command starts:",
            "",
            "| segment [s] | command (vx, vy, yaw rate) | mean velocity [m/s] | yaw rate [rad/s] |",
            "| --- | --- | --- | --- |",
        ]
        for segment in r["segments"]:
            c = segment["command"]
            v = segment.get("mean_velocity_m_s")
            lines.append(
                f"| {segment['t'][0]:g}-{segment['t'][1]:g} | {c['vx']:g}, {c['vy']:g}, "
                f"{c['yaw_rate']:g} | {vec(v)} | {num(segment.get('mean_yaw_rate_rad_s'))} |"
            )
    return "\n".join(lines) + "\n"


def run_figures(
    figures: Sequence[WalkFigure], jobs: int, out: Path | None = None
) -> list[dict[str, Any]]:
    """Every figure's result, in order, ``jobs`` walks at once (each walk's files
    in ``out / name`` when ``out`` is given)."""
    if jobs <= 1:  # each line as its walk ends (a long run shows its progress)
        results = []
        for f in figures:
            results.append(_run_one(f, out))
            print(line(results[-1]), flush=True)
        return results
    from multiprocessing import get_context

    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        return list(pool.map(_run_one, figures, [out] * len(figures)))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=1, help="walks at once (default 1)")
    parser.add_argument("--only", action="append", help="figure name (repeatable)")
    parser.add_argument(
        "--out",
        type=Path,
        help="write results.json, table.md and each walk's summary and trajectory here",
    )
    parser.add_argument(
        "--table", type=Path, help="print the Markdown table of an earlier run's results.json"
    )
    args = parser.parse_args(argv)
    if args.table is not None:
        print(markdown_table(json.loads(args.table.read_text())), end="")
        return 0
    figures = [f for f in FIGURES if not args.only or f.name in args.only]
    if not figures:
        parser.error(f"no figure named {args.only}; known: {[f.name for f in FIGURES]}")
    results = run_figures(figures, args.jobs, args.out)
    if args.jobs > 1:
        for r in results:
            print(line(r))
    if args.out is not None:
        from udewalk.io import dumps_strict, write_text_atomic

        args.out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(args.out / "results.json", dumps_strict(results, indent=1) + "\n")
        write_text_atomic(args.out / "table.md", markdown_table(results))
    done = [r for r in results if r.get("outcome") != "pending"]
    return 0 if all(r.get("feasible") for r in done) else 1


if __name__ == "__main__":
    sys.exit(main())
