"""The default ten-step kinematic walks keep their whole-body ZMP in the support polygon;
a rigid-body plant's walk is judged against the soles in contact (constructed data)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import placo
import pytest

from udewalk.experiments.walk import WalkConfig, run_walk
from udewalk.experiments.walk_tuning import default_tuning
from udewalk.metrics import kinematic_walk_zmp_metrics, zmp_margins_to_support
from udewalk.metrics.multibody_zmp import contact_walk_zmp_metrics
from udewalk.planning import PlacoWalkPlanner
from udewalk.robots import load_robot
from udewalk.walking.whole_body_pass import placo_multibody_zmp_of
from udewalk.wholebody.ik import WalkIk

G = 9.81


def _swaying_body(A: float, W: float, z: float, t: np.ndarray) -> tuple[pin.Model, np.ndarray]:
    """A point mass on a free flyer, its CoM at ``(A sin(W t), 0, z)``: its ZMP is
    ``(A (1 + z W^2 / g) sin(W t), 0)``."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(
        joint, pin.Inertia(5.0, np.zeros(3), np.eye(3) * 0.1), pin.SE3.Identity()
    )
    q = np.array(
        [pin.SE3ToXYZQUAT(pin.SE3(np.eye(3), np.array([A * math.sin(W * s), 0.0, z]))) for s in t]
    )
    return model, q


def _two_soles(n: int, y: float) -> np.ndarray:
    soles = np.tile(np.eye(4), (n, 2, 1, 1))
    soles[:, 0, 1, 3], soles[:, 1, 1, 3] = y, -y  # left, right
    return soles


BOX = np.array([[0.05, 0.05], [-0.05, 0.05], [-0.05, -0.05], [0.05, -0.05]])  # 10 x 10 cm


def test_contact_zmp_of_a_sway_over_both_soles_is_the_analytic_margin() -> None:
    """Both 10 cm soles (y = +-6 cm) in contact: the hull spans x in [-5, 5] cm, so the
    ZMP's margin is 5 cm minus its analytic peak A (1 + z W^2 / g) = 131 mm, outside
    while |ZMP_x| > 5 cm; the key says it is judged against the contact soles."""
    dt, A, W, z = 1e-3, 0.04, 2 * math.pi * 0.84, 0.8
    t = np.arange(0.0, 2.0, dt)
    model, q = _swaying_body(A, W, z, t)
    touching = np.ones((len(t), 2), dtype=bool)
    metrics = contact_walk_zmp_metrics(
        model, t, q, _two_soles(len(t), 0.06), touching, (BOX, BOX), dt
    )
    peak = A * (1.0 + z * W**2 / G)
    assert metrics["zmp_multibody_min_margin_m"] == pytest.approx(0.05 - peak, abs=1e-5)
    expected = dt * np.count_nonzero(np.abs(peak * np.sin(W * t)) > 0.05)
    assert expected > 0.5
    assert metrics["zmp_multibody_outside_s"] == pytest.approx(expected, abs=8 * dt)
    assert metrics["zmp_multibody_support"] == "contact"


def test_contact_zmp_follows_the_soles_in_contact_not_a_plan() -> None:
    """A sway that stays inside both soles (peak 33 mm < 5 cm), the right foot off the
    floor from 0.5 to 1.0 s: the left sole alone spans y in [1, 11] cm, the ZMP at
    y = 0 is 1 cm outside it for that half second less the 5 ms stencil each side
    (the right sole still supports the samples whose stencil it touches). A tick with
    no sole in contact counts as outside and not in the smallest margin."""
    dt, A, W, z = 1e-3, 0.01, 2 * math.pi * 0.84, 0.8
    t = np.arange(0.0, 2.0, dt)
    model, q = _swaying_body(A, W, z, t)
    touching = np.ones((len(t), 2), dtype=bool)
    soles = _two_soles(len(t), 0.06)
    both = contact_walk_zmp_metrics(model, t, q, soles, touching, (BOX, BOX), dt)
    assert both["zmp_multibody_outside_s"] == 0.0
    assert both["zmp_multibody_min_margin_m"] == pytest.approx(
        0.05 - A * (1.0 + z * W**2 / G), abs=1e-5
    )
    touching[500:1000, 1] = False
    single = contact_walk_zmp_metrics(model, t, q, soles, touching, (BOX, BOX), dt)
    assert single["zmp_multibody_outside_s"] == pytest.approx(0.5 - 2 * 0.005, abs=1.5 * dt)
    assert single["zmp_multibody_min_margin_m"] == pytest.approx(-0.01, abs=1e-9)
    assert 0.505 <= single["zmp_multibody_t_worst_s"] < 0.995
    touching[1500:1600] = False  # 0.1 s with no sole on the floor
    flight = contact_walk_zmp_metrics(model, t, q, soles, touching, (BOX, BOX), dt)
    assert flight["zmp_multibody_outside_s"] == pytest.approx(
        single["zmp_multibody_outside_s"] + 0.1 - 2 * 0.005, abs=1.5 * dt
    )
    assert flight["zmp_multibody_min_margin_m"] == pytest.approx(-0.01, abs=1e-9)
    touching[:] = False
    assert set(contact_walk_zmp_metrics(model, t, q, soles, touching, (BOX, BOX), dt).values()) == {
        None
    }


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["talos", "g1", "small_humanoid"])
def test_default_kinematic_walk_keeps_the_multibody_zmp_inside(robot: str) -> None:
    result = run_walk(
        WalkConfig(robot=robot, steps=10, plant="lipm", write_plots=False, write_replay=False)
    )
    assert result.outcome == "completed"
    data = result.data
    metrics = kinematic_walk_zmp_metrics(
        load_robot(robot).model, data["t"], data["q"], result.reference, 1e-3
    )
    assert metrics["zmp_multibody_outside_s"] == 0.0
    assert metrics["zmp_multibody_min_margin_m"] > 0.002
    # The walk's summary states the same figures.
    for key in ("zmp_multibody_outside_s", "zmp_multibody_min_margin_m"):
        assert result.summary[key] == metrics[key]


@pytest.mark.slow
def test_g1_without_the_dynamics_filter_leaves_the_polygon() -> None:
    # The same plan, LIPM only: its whole-body ZMP leaves the soles (issue 7: 10.5 %).
    robot = load_robot("g1")
    gait = default_tuning(robot).gait
    placo_robot = robot.make_placo_robot()
    placo.seed(0)
    ik = WalkIk(placo_robot)
    T_world_left = placo.flatten_on_floor(placo_robot.get_T_world_left())
    ik.reach_initial_pose(T_world_left, gait.feet_spacing, gait.com_height, gait.trunk_pitch)
    length = round(2.0 / 3.0 * gait.max_step_length, 3)
    reference = PlacoWalkPlanner(placo_robot, gait, dynamics_filter=None).plan(10, length)
    zmp = placo_multibody_zmp_of(placo_robot, 1e-3)(reference)
    t = reference.t_start + 1e-3 * np.arange(len(zmp))
    margins = zmp_margins_to_support(t, zmp, reference, 1e-3)
    assert margins.outside_s > 0.5
    assert margins.min_margin < -0.01
