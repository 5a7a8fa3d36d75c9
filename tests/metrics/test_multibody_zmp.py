"""Multibody ZMP of constructed motions with a known ZMP, and its support margins."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from udewalk.metrics import (
    finite_difference_motion,
    kinematic_walk_zmp_metrics,
    multibody_zmp,
    zmp_margins_to_support,
)
from udewalk.planning import SupportPolygon

G = 9.81
MASS = 5.0
INERTIA = np.diag([0.3, 0.2, 0.1])  # about the body's CoM [kg m^2]


def free_body(com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> pin.Model:
    """One rigid body on a free flyer, its CoM ``com_offset`` from the joint."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(
        joint, pin.Inertia(MASS, np.array(com_offset), INERTIA), pin.SE3.Identity()
    )
    return model


def q_at(p: object, R: np.ndarray | None = None) -> np.ndarray:
    rotation = np.eye(3) if R is None else R
    return pin.SE3ToXYZQUAT(pin.SE3(rotation, np.asarray(p, dtype=float)))


def test_point_body_with_known_acceleration_has_the_lipm_zmp() -> None:
    model = free_body()
    c = np.array([0.1, -0.05, 0.8])
    a_lin = np.array([1.5, -0.7, 0.4])
    v = np.array([0.3, 0.1, 0.0, 0.0, 0.0, 0.0])  # no rotation: local = world
    a = np.concatenate([a_lin, np.zeros(3)])
    for ground in (0.0, 0.1):
        zmp = multibody_zmp(model, [q_at(c)], [v], [a], ground)
        expected = c[:2] - (c[2] - ground) * a_lin[:2] / (G + a_lin[2])
        np.testing.assert_allclose(zmp[0], expected, atol=1e-12)


def test_angular_acceleration_shifts_the_zmp_by_the_momentum_rate() -> None:
    # A body spinning up about y and x at its CoM: L' = I alpha, p = c + (-L'_y, L'_x) / (m g).
    model = free_body()
    c = np.array([0.0, 0.0, 0.7])
    alpha = np.array([2.0, 3.0, 0.0])
    a = np.concatenate([np.zeros(3), alpha])
    zmp = multibody_zmp(model, [q_at(c)], [np.zeros(6)], [a])
    dL = INERTIA @ alpha
    np.testing.assert_allclose(zmp[0], [-dL[1] / (MASS * G), dL[0] / (MASS * G)], atol=1e-12)


def test_finite_differences_of_a_sampled_motion_give_the_analytic_zmp() -> None:
    # CoM offset from the joint and the base yawed 90 deg: the free-flyer velocity is
    # in the base frame, so this checks the differences on the manifold too.
    offset = (0.05, 0.0, 0.1)
    model = free_body(offset)
    R = pin.utils.rotate("z", math.pi / 2)
    dt, A, W, z = 1e-3, 0.04, 2 * math.pi * 1.5, 0.8
    t = np.arange(0.0, 1.0, dt)
    com_x = A * np.sin(W * t)
    joint_positions = [np.array([x, 0.0, z]) - R @ np.array(offset) for x in com_x]
    q = np.array([q_at(p, R) for p in joint_positions])
    motion = finite_difference_motion(model, q, dt)
    zmp = multibody_zmp(model, motion.q, motion.v, motion.a)
    expected_x = com_x + z * A * W**2 * np.sin(W * t) / G  # c - z c'' / g
    # Central differences err by (W dt)^2 / 12 of c'': 2 um of ZMP here.
    np.testing.assert_allclose(zmp[1:-1, 0], expected_x[1:-1], atol=5e-6)
    np.testing.assert_allclose(zmp[1:-1, 1], 0.0, atol=1e-9)


def test_margins_to_support_count_the_time_outside() -> None:
    dt = 0.01
    polygon = SupportPolygon(np.array([[-0.1, -0.05], [0.1, -0.05], [0.1, 0.05], [-0.1, 0.05]]))
    t = np.arange(10) * dt
    zmp = np.zeros((10, 2))
    zmp[3:6, 0] = [0.11, 0.15, 0.12]  # 30 ms outside, up to 50 mm
    zmp[8, 1] = 0.04  # inside, 10 mm from the edge
    margins = zmp_margins_to_support(t, zmp, [polygon] * 10, dt)
    assert margins.outside_s == pytest.approx(0.03)
    assert margins.min_margin == pytest.approx(-0.05)
    assert margins.t_worst == pytest.approx(0.04)
    assert margins.outside_fraction == pytest.approx(0.3)
    zmp[3:6, 0] = 0.0
    inside = zmp_margins_to_support(t, zmp, [polygon] * 10, dt)
    assert inside.outside_s == 0.0
    assert inside.min_margin == pytest.approx(0.01)


def test_kinematic_walk_metrics_of_a_body_swaying_past_the_sole() -> None:
    # The point body sways in x; its ZMP c - z c''/g = A (1 + z W^2 / g) sin(W t) reaches
    # 1.6 A = 64 mm, past a sole 100 mm long (50 mm to the edge).
    model = free_body()
    dt, A, W, z = 1e-3, 0.04, 2 * math.pi * 0.84, 0.8
    t = np.arange(0.0, 2.0, dt)
    q = np.array([q_at([A * math.sin(W * s), 0.0, z]) for s in t])
    sole = SupportPolygon(np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]]))
    metrics = kinematic_walk_zmp_metrics(model, t, q, [sole] * len(t), dt)
    peak = A * (1.0 + z * W**2 / G)
    assert metrics["zmp_multibody_min_margin_m"] == pytest.approx(0.05 - peak, abs=1e-5)
    # Outside while |peak sin(W t)| > 50 mm (to a sample at each crossing).
    expected = dt * np.count_nonzero(np.abs(peak * np.sin(W * t)) > 0.05)
    assert expected > 0.5
    assert metrics["zmp_multibody_outside_s"] == pytest.approx(expected, abs=8 * dt)


def test_kinematic_walk_metrics_of_a_cut_short_walk_are_none() -> None:
    model = free_body()
    sole = SupportPolygon(np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]]))
    q = np.array([q_at([0.0, 0.0, 0.8])] * 2)
    metrics = kinematic_walk_zmp_metrics(model, [0.0, 1e-3], q, [sole] * 2, 1e-3)
    assert set(metrics.values()) == {None}
    q20 = np.array([q_at([0.0, 0.0, 0.8])] * 20)
    t20 = np.arange(20) * 1e-3
    metrics = kinematic_walk_zmp_metrics(model, t20, q20, [sole] * 20, 1e-3)
    assert metrics["zmp_multibody_min_margin_m"] == pytest.approx(0.05)
    q20[10, 0] = np.nan
    cut = kinematic_walk_zmp_metrics(model, t20, q20, [sole] * 20, 1e-3)
    assert cut["zmp_multibody_outside_s"] is None


def test_a_wider_stencil_keeps_the_motion_and_not_a_one_sample_kink() -> None:
    model = free_body()
    dt, A, W, z = 1e-3, 0.04, 2 * math.pi * 1.5, 0.8
    t = np.arange(0.0, 1.0, dt)
    q = np.array([q_at([A * math.sin(W * s), 0.0, z]) for s in t])
    q[500, 0] += 1e-6  # a 1 um kink of one sample (solver round-off)
    expected_x = A * np.sin(W * t) * (1.0 + z * W**2 / G)
    raw = finite_difference_motion(model, q, dt)
    wide = finite_difference_motion(model, q, dt, stride=5)
    zmp_raw = multibody_zmp(model, raw.q, raw.v, raw.a)[:, 0]
    zmp_wide = multibody_zmp(model, wide.q, wide.v, wide.a)[:, 0]
    # Twice differenced at 1 ms the kink is 2 m/s^2: 16 cm of ZMP; at 5 ms, 6 mm.
    assert abs(zmp_raw[500] - expected_x[500]) > 0.1
    np.testing.assert_allclose(zmp_wide[5:-5], expected_x[5:-5], atol=1e-2)
    assert abs(zmp_wide[500] - expected_x[500]) < 7e-3
    np.testing.assert_allclose(wide.a[:5], np.tile(wide.a[5], (5, 1)))
