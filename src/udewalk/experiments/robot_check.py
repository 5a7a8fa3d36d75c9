"""``udewalk robot check SPEC``: every model of a spec built, each problem reported with its fix.

In order: the spec is read; Pinocchio loads the model (the generated URDFs are
written on the way); the models' own checks
(:func:`udewalk.robots.spec_check.model_findings`: repairs, posture, feet, joint
limits); PlaCo and MuJoCo load the model (MuJoCo's mass equal to Pinocchio's);
last, the robot stands :data:`STAND_TIME` in MuJoCo under the walking controller
with no push, both soles in contact and flat (:data:`FOOT_TILT_TOLERANCE`) at the
end. The report is ``ok`` only when nothing is an error.

It lives with the experiments, not with the robot specs, because the stand is a
closed-loop run of the controller on the simulator.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from udewalk.errors import UdewalkError
from udewalk.experiments.push import STANDING_SETTLING_TIME
from udewalk.metrics.balance import BalanceCriteria
from udewalk.plants.mujoco_plant import MujocoPlant
from udewalk.robots.loader import load_robot, load_spec
from udewalk.robots.spec_check import Finding, fix_hint, model_findings
from udewalk.runner import Scenario, run
from udewalk.walking import WalkingConfig, WalkingController

#: How long [s] the robot must stand balanced in MuJoCo.
STAND_TIME = 2.0
#: Largest sole tilt [rad] at the end of the stand for the feet to count as flat.
FOOT_TILT_TOLERANCE = 0.02
#: Relative tolerance of MuJoCo's total mass against Pinocchio's.
MASS_RTOL = 1e-6


@dataclass
class CheckReport:
    """Findings of :func:`check_spec`.

    Attributes:
        spec: The spec checked.
        findings: Every finding, in order.
        stood: Whether the robot stood :data:`STAND_TIME` in MuJoCo (None: not run).
        timings: Seconds per stage.
    """

    spec: str
    findings: list[Finding] = field(default_factory=list)
    stood: bool | None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """No error and the stand (when run) succeeded."""
        return not any(f.level == "error" for f in self.findings) and self.stood is not False

    def count(self, level: str) -> int:
        """Number of findings of ``level``."""
        return sum(f.level == level for f in self.findings)

    def summary(self) -> str:
        """The last line: pass or fail, and the counts."""
        state = "PASS" if self.ok else "FAIL"
        stand = {True: "stood", False: "did not stand", None: "stand not run"}[self.stood]
        return (
            f"robot check {self.spec}: {state} ({self.count('error')} errors, "
            f"{self.count('repaired')} repaired in the cache, {stand})"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "spec": self.spec,
            "ok": self.ok,
            "stood": self.stood,
            "errors": self.count("error"),
            "repaired": self.count("repaired"),
            "findings": [asdict(f) for f in self.findings],
            "timings_s": self.timings,
        }


def check_spec(name_or_path: str | Path, *, stand: bool = True) -> CheckReport:
    """Build every model of a spec and report what is wrong, what was repaired and how.

    Args:
        name_or_path: A spec file's path or a shipped robot's name.
        stand: Also stand the robot :data:`STAND_TIME` in MuJoCo.
    """
    report = CheckReport(spec=str(name_or_path))
    add = report.findings.append
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        report.timings[stage] = round(now - clock, 3)
        clock = now

    try:
        spec = load_spec(name_or_path)
    except UdewalkError as exc:
        add(Finding("error", str(exc), str(name_or_path), "fix the field the message names"))
        return report
    try:
        robot = load_robot(spec)
    except UdewalkError as exc:
        add(
            Finding(
                "error", f"Pinocchio model: {exc}", str(spec.source or spec.name), fix_hint(exc)
            )
        )
        lap("pinocchio")
        return report
    lap("pinocchio")
    report.findings.extend(model_findings(robot))
    try:
        robot.make_placo_robot()
        add(Finding("ok", "PlaCo HumanoidRobot loads the generated URDF"))
    except UdewalkError as exc:
        add(Finding("error", f"PlaCo: {exc}", str(robot.urdf_path), fix_hint(exc)))
    lap("placo")
    mujoco_ok = _check_mujoco(robot, add)
    lap("mujoco")
    if stand and mujoco_ok and not any(f.level == "error" for f in report.findings):
        report.stood = _stand(spec, robot, add)
        lap("stand")
    return report


def _check_mujoco(robot: Any, add: Any) -> bool:
    try:
        plant = MujocoPlant(robot)
    except UdewalkError as exc:
        add(Finding("error", f"MuJoCo: {exc}", str(robot.mujoco_urdf_path), fix_hint(exc)))
        return False
    mass = float(np.sum(plant.model.body_mass))
    if not math.isclose(mass, robot.mass, rel_tol=MASS_RTOL):
        add(
            Finding(
                "error",
                f"MuJoCo's model has {mass:.6f} kg, Pinocchio's {robot.mass:.6f} kg",
                str(robot.mujoco_urdf_path),
                "give every moving link an <inertial> in the URDF",
            )
        )
    else:
        add(Finding("ok", f"MuJoCo model builds: {mass:.4f} kg as in Pinocchio, nu = {plant.nu}"))
    return True


def _stand(spec: Any, robot: Any, add: Any) -> bool:
    """Stand with no push: balance held :data:`STAND_TIME`, both soles flat at the end.

    The standing loop of ``udewalk push`` (the walking controller with zero steps,
    whole-body inverse dynamics, the run loop's balance decision) on MuJoCo.
    """
    try:
        controller = WalkingController(
            robot,
            WalkingConfig(
                mode="dynamics",
                steps=0,
                settling_time=STANDING_SETTLING_TIME,
                com_height=robot.com_height,
                dt=1e-3,
            ),
        )
        plant = MujocoPlant(robot)
        criteria = BalanceCriteria(hold_time=STAND_TIME, horizon=STAND_TIME + 1.0)
        result = run(controller, plant, Scenario(duration=0.1, balance_from=0.1, criteria=criteria))
    except UdewalkError as exc:
        add(Finding("error", f"standing in MuJoCo: {exc}", spec.name, fix_hint(exc)))
        return False
    truth = plant.truth()
    tilts = [
        math.acos(max(-1.0, min(1.0, float(T[2, 2])))) for T in np.asarray(truth.T_world_soles)
    ]
    detail = (
        f"outcome {result.outcome} at t = {truth.t:.2f} s, base tilt {truth.base_tilt:.4f} rad, "
        f"sole tilts {tilts[0]:.4f} and {tilts[1]:.4f} rad, feet in contact "
        f"{[bool(c) for c in truth.feet_in_contact]}"
    )
    flat = all(truth.feet_in_contact) and max(tilts) <= FOOT_TILT_TOLERANCE
    if result.outcome != "recovered" or not flat:
        failure = f" ({result.failure['message']})" if result.failure else ""
        add(
            Finding(
                "error",
                f"the robot did not stand {STAND_TIME:g} s in MuJoCo with its feet flat "
                f"(tilt <= {FOOT_TILT_TOLERANCE:g} rad): {detail}{failure}",
                spec.name,
                "check the foot rectangle and collision, the posture and the effort limits",
            )
        )
        return False
    add(Finding("ok", f"stood {STAND_TIME:g} s in MuJoCo with no push: {detail}"))
    return True
