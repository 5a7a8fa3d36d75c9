"""The checks of a robot spec that need only its models: findings with their fixes.

What :func:`model_findings` reports of a loaded robot: the URDF repairs made in
the cache (inertias, Collada meshes converted for MuJoCo:
:mod:`udewalk.robots._urdf`); the initial posture's soles parallel, level and
mirrored within :data:`~udewalk.robots.robot.SOLE_ANGLE_TOLERANCE` and
:data:`~udewalk.robots.robot.SOLE_POSITION_TOLERANCE`; the trunk upright over the
flat soles (within :data:`TRUNK_TILT_TOLERANCE`) with the CoM inside their support
polygon (each foot's own rectangle); the feet's rectangles, with a warning when the
one rectangle centred on the sole frames that PlaCo's planner and the whole-body
QP's contacts take is smaller than a foot's own (an offset, or feet that differ);
effort and velocity limits on every joint, a velocity limit outside
:data:`TYPICAL_VELOCITY_LIMITS` being a warning that says what the whole-body QP's
velocity rows will do with it.

``udewalk robot check`` (:func:`udewalk.experiments.robot_check.check_spec`) adds
what needs a simulation: PlaCo and MuJoCo load the model, and the robot stands in
MuJoCo under the walking controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from udewalk.robots.spec import FootSpec

#: Largest tilt [rad] of the trunk's z axis from the vertical when the soles lie flat at q0.
TRUNK_TILT_TOLERANCE = 0.05
#: Joint velocity limits [rad/s] of humanoid actuators: Talos' URDF has 1 to 7,
#: Unitree G1's 20 to 37 (the fastest electric humanoid joints, ~35-40 rad/s at the
#: joint). A limit outside is a warning: a unit slip (deg/s, rpm) or a placeholder
#: (iCub's URDF has 100 on every joint).
TYPICAL_VELOCITY_LIMITS = (0.5, 50.0)


@dataclass(frozen=True)
class Finding:
    """One line of the report.

    Attributes:
        level: ``"error"`` (the check fails), ``"repaired"`` (fixed in the cache),
            ``"warning"`` (works, but not as one may expect), ``"ok"`` (a measured
            value within its tolerance).
        what: What was found, with the values.
        where: The file, link or joint concerned.
        fix: What to do about it (empty for ``ok``).
    """

    level: str
    what: str
    where: str = ""
    fix: str = ""

    def line(self) -> str:
        """One human-readable line."""
        where = f" [{self.where}]" if self.where else ""
        fix = f" -> fix: {self.fix}" if self.fix else ""
        return f"{self.level:>8}: {self.what}{where}{fix}"


def model_findings(robot: Any) -> list[Finding]:
    """What the loaded models of ``robot`` show: repairs, posture, feet and limits."""
    findings: list[Finding] = []
    _report_repairs(robot, findings.append)
    _check_posture(robot, findings.append)
    _check_limits(robot, findings.append)
    return findings


def _report_repairs(robot: Any, add: Any) -> None:
    """One finding per inertia repaired, one for all meshes converted."""
    converted = []
    for line in robot.urdf_repairs:
        kind, _, text = line.partition(": ")
        if kind == "converted":
            converted.append(text)
        else:
            add(Finding("repaired", text, fix="none needed (the cache has it); or fix the URDF"))
    if converted:
        ups: dict[str, int] = {}
        for text in converted:
            up = text.split("up axis ")[1][0] if "up axis " in text else "?"
            ups[up] = ups.get(up, 0) + 1
        axes = ", ".join(f"{n} {axis}-up" for axis, n in sorted(ups.items()))
        folder = Path(converted[0].rsplit(" to STL ", 1)[-1].split(",")[0]).parent
        add(
            Finding(
                "repaired",
                f"{len(converted)} collision meshes MuJoCo cannot read (.dae; {axes}) converted "
                f"to z-up STL in {folder}",
                str(robot.source_urdf),
                "none needed (the cache has them); or ship STL meshes",
            )
        )


def fix_hint(exc: Exception) -> str:
    """The fix to suggest for an error of the models' loading."""
    text = str(exc)
    if "initial_posture" in text:
        return "change initial_posture (`udewalk robot init` solves one by IK)"
    if "com_height" in text:
        return "set walking.com_height to the measured value"
    if "inertia" in text or "mass" in text:
        return "correct the link's <inertial> in the URDF"
    if "mesh" in text:
        return "point the mesh filename at an existing file"
    return "fix what the message names"


def _check_posture(robot: Any, add: Any) -> None:
    import pinocchio as pin

    from udewalk.robots.robot import SOLE_ANGLE_TOLERANCE, SOLE_POSITION_TOLERANCE

    T_l = robot.frame_placement("left_foot")
    T_r = robot.frame_placement("right_foot")
    T_t = robot.frame_placement("trunk")
    parallel = float(np.linalg.norm(pin.log3(T_l.rotation.T @ T_r.rotation)))
    height = abs(float(T_l.translation[2] - T_r.translation[2]))
    T_b_l = T_t.inverse() * T_l  # mirror symmetry about the trunk's x-z plane
    T_b_r = T_t.inverse() * T_r
    mirror = float(
        np.linalg.norm(T_b_l.translation - np.array([1.0, -1.0, 1.0]) * T_b_r.translation)
    )
    add(
        Finding(
            "ok",
            f"soles at q0: angle between them {parallel:.3e} rad (<= {SOLE_ANGLE_TOLERANCE:g}), "
            f"height difference {height:.3e} m, mirror asymmetry {mirror:.3e} m "
            f"(<= {SOLE_POSITION_TOLERANCE:g} m)",
        )
    )
    tilt = math.acos(max(-1.0, min(1.0, float(T_t.rotation[2, 2]))))
    if tilt > TRUNK_TILT_TOLERANCE:
        add(
            Finding(
                "error",
                f"the trunk is tilted {tilt:.4f} rad from the vertical when both soles lie flat "
                f"(> {TRUNK_TILT_TOLERANCE:g} rad): the soles are not flat under the trunk",
                "initial_posture",
                "change the leg angles (hip + knee + ankle pitch) or let `udewalk robot init` "
                "solve them",
            )
        )
    else:
        add(Finding("ok", f"trunk tilt over the flat soles {tilt:.2e} rad"))
    for finding in foot_findings(robot.spec.foot):
        add(finding)
    margin = _com_margin(robot)
    if margin < 0.0:
        add(
            Finding(
                "error",
                f"the CoM at q0 is {-margin:.4f} m outside the feet's support polygon",
                "initial_posture",
                "move the CoM over the feet (`udewalk robot init` puts it over their midpoint)",
            )
        )
    else:
        add(Finding("ok", f"CoM at q0 {margin:.4f} m inside the support polygon"))


def _com_margin(robot: Any) -> float:
    """Distance [m] of the CoM's ground projection inside the hull of both feet's rectangles."""
    import pinocchio as pin
    from scipy.spatial import ConvexHull

    corners = []
    for side in ("left", "right"):
        T = robot.frame_placement(f"{side}_foot")
        rect = robot.spec.foot.rectangle(side)
        for sx in (-0.5, 0.5):
            for sy in (-0.5, 0.5):
                p = np.array(
                    [rect.offset[0] + sx * rect.length, rect.offset[1] + sy * rect.width, 0.0]
                )
                corners.append((T.act(p))[:2])
    pts = np.array(corners)
    hull = ConvexHull(pts)
    c = pin.centerOfMass(robot.model, robot.model.createData(), robot.q0)[:2]
    # Facet equations n.x + d <= 0 inside, n unit.
    return float(np.min(-(hull.equations[:, :2] @ c + hull.equations[:, 2])))


def foot_findings(foot: FootSpec) -> list[Finding]:
    """The feet's rectangles, and a warning when the walking rectangle is smaller.

    PlaCo's walk planner takes one foot length and width, a rectangle centred on
    the sole frame, for both feet; so do the whole-body QP's planar contacts.
    They get :attr:`~udewalk.robots.FootSpec.planner_rectangle`, the largest such
    rectangle inside both feet's own: conservative, since the planned ZMP and the
    contact CoPs then lie inside whichever foot is on the ground. An offset
    shrinks it by twice the offset; feet that differ shrink it to the smaller.
    """
    left, right = foot.rectangles

    def describe(rect: Any) -> str:
        offset = (
            f" at offset ({rect.offset[0]:+.4f}, {rect.offset[1]:+.4f})" if any(rect.offset) else ""
        )
        return f"{rect.length:.4f} x {rect.width:.4f} m{offset}"

    where = "[foot.left], [foot.right]" if foot.per_foot else "[foot]"
    if foot.per_foot:
        text = f"foot rectangles: left {describe(left)}, right {describe(right)}"
    else:
        text = f"foot rectangle (both feet): {describe(left)}"
    findings = [Finding("ok", text + " in their sole frames")]
    walk = foot.planner_rectangle
    area = walk.length * walk.width
    kept = [area / (r.length * r.width) for r in (left, right)]
    if min(kept) < 1.0 - 1e-9:
        causes = []
        if any(any(r.offset) for r in (left, right)):
            causes.append("an offset shrinks it by twice the offset along each axis")
        if foot.per_foot and left != right and left != _mirrored(right):
            causes.append("the feet differ: it is inside both")
        findings.append(
            Finding(
                "warning",
                f"the walking rectangle is {walk.length:.4f} x {walk.width:.4f} m, "
                f"{100 * kept[0]:.0f} % of the left foot's area and {100 * kept[1]:.0f} % of "
                "the right's: PlaCo's walk planner and the whole-body QP's contacts take one "
                f"rectangle centred on the sole frame for both feet ({'; '.join(causes)}); "
                "the balance metrics, the CoP checks and the capture-point bounds use each "
                "foot's own rectangle",
                where,
                "put each sole frame at its rectangle's centre (no offset) to walk on the "
                "whole foot",
            )
        )
    return findings


def _mirrored(rect: Any) -> Any:
    """The rectangle mirrored about its sole frame's x-z plane (the other foot's twin)."""
    return type(rect)(rect.length, rect.width, (rect.offset[0], -rect.offset[1]))


def velocity_limit_findings(names: Any, velocity_limit: Any) -> list[Finding]:
    """Warnings for joint velocity limits outside :data:`TYPICAL_VELOCITY_LIMITS`.

    The whole-body QP (:class:`~udewalk.wholebody.InverseDynamicsController`) bounds
    the next tick's joint velocity, ``|v + qdd dt| <= v_max``, and caps its
    joint-limit braking at ``v_max / (2 dt)``; the walk summaries count velocity
    violations against the same limits.
    """
    low, high = TYPICAL_VELOCITY_LIMITS
    limits = [(str(n), float(v)) for n, v in zip(names, velocity_limit, strict=True)]
    findings = []
    fast = [(n, v) for n, v in limits if math.isfinite(v) and v > high]
    slow = [(n, v) for n, v in limits if 0.0 < v < low]

    def listed(items: list[tuple[str, float]]) -> str:
        shown = ", ".join(f"{n} {v:g}" for n, v in items[:6])
        return shown + (f" and {len(items) - 6} more" if len(items) > 6 else "")

    if fast:
        findings.append(
            Finding(
                "warning",
                f"{len(fast)} joints have velocity limits above {high:g} rad/s, far beyond "
                f"humanoid actuators ({low:g}-{high:g} rad/s): {listed(fast)} rad/s. The "
                "whole-body QP's velocity rows |v + qdd dt| <= v_max will never bind, so these "
                "joints are limited only by their torque, and the walk summaries' "
                "joint_velocity_violations (and --strict) cannot flag them moving too fast",
                "URDF <limit velocity>",
                "set each joint's real actuator speed in the URDF's <limit velocity=...>",
            )
        )
    if slow:
        findings.append(
            Finding(
                "warning",
                f"{len(slow)} joints have velocity limits below {low:g} rad/s: {listed(slow)} "
                "rad/s. The whole-body QP will hold them to it (|v + qdd dt| <= v_max) and "
                "brake them at their position limits at no more than v_max / (2 dt); a gait "
                "that needs them faster lags, is counted as joint_velocity_violations (exit 1 "
                "with --strict) or makes the QP infeasible (qp_failed, joint_velocity)",
                "URDF <limit velocity>",
                "check the unit (rad/s) against the actuator's data sheet; if it is real, "
                "walk slower (a longer single support)",
            )
        )
    return findings


def _check_limits(robot: Any, add: Any) -> None:
    missing = []
    for k, name in enumerate(robot.joint_names):
        parts = [
            label
            for label, value in (
                ("effort", robot.effort_limit[k]),
                ("velocity", robot.velocity_limit[k]),
            )
            if not (math.isfinite(float(value)) and float(value) > 0.0)
        ]
        if not robot.position_upper[k] > robot.position_lower[k]:
            parts.append("position")
        if parts:
            missing.append(f"{name} ({', '.join(parts)})")
    if missing:
        add(
            Finding(
                "error",
                f"{len(missing)} joints without limits: {', '.join(missing)}",
                str(robot.source_urdf),
                'add <limit lower=".." upper=".." effort=".." velocity=".."/> to each joint',
            )
        )
    else:
        add(
            Finding(
                "ok", f"position, effort and velocity limits on all {len(robot.joint_names)} joints"
            )
        )
    for finding in velocity_limit_findings(robot.joint_names, robot.velocity_limit):
        add(finding)
