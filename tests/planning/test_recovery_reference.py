"""The closed-form recovery reference: starts at the measured state, continuous, converges."""

from __future__ import annotations

import math

import numpy as np
import pytest

from udewalk.planning.footsteps import Footstep
from udewalk.planning.recovery_reference import RecoveryStepReference

OMEGA = math.sqrt(9.81 / 0.88)


def _sole(x: float, y: float, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _reference(t_lift: float = 1.05, swing_z: float = 0.0, v_swing=(0.0, 0.0, 0.0)):
    return RecoveryStepReference(
        t0=1.0,
        omega=OMEGA,
        p_world_com=[0.02, -0.01, 0.9],
        v_world_com=[0.4, 0.1, 0.0],
        com_height=0.88,
        stance=Footstep("right", _sole(0.0, -0.1)),
        T_world_swing=_sole(0.0, 0.1, swing_z),
        v_world_swing=v_swing,
        p_world_landing=[0.25, 0.12],
        t_lift=t_lift,
        t_touchdown=1.45,
        R_world_trunk=np.eye(3),
        foot_length=0.2,
        foot_width=0.12,
        foot_height=0.05,
    )


def test_starts_at_the_measured_state_and_is_continuous_at_touchdown() -> None:
    ref = _reference()
    s0 = ref.sample(1.0)
    np.testing.assert_allclose(s0.p_world_com[:2], [0.02, -0.01], atol=1e-12)
    np.testing.assert_allclose(s0.v_world_com[:2], [0.4, 0.1], atol=1e-12)
    assert s0.p_world_com[2] == 0.88
    before, after = ref.sample(1.45 - 1e-7), ref.sample(1.45)
    np.testing.assert_allclose(before.p_world_com, after.p_world_com, atol=1e-6)
    np.testing.assert_allclose(before.v_world_com, after.v_world_com, atol=1e-5)
    # The capture point follows p + (xi0 - p) e^{omega tau} until touchdown ...
    xi0 = np.array([0.02, -0.01]) + np.array([0.4, 0.1]) / OMEGA
    p = np.array([0.0, -0.1])
    np.testing.assert_allclose(ref.dcm(1.45), p + (xi0 - p) * math.exp(OMEGA * 0.45), atol=1e-9)
    # ... then converges to the feet's midpoint, and so does the CoM (at rest).
    mid = 0.5 * (np.array([0.0, -0.1]) + np.array([0.25, 0.12]))
    late = ref.sample(30.0)
    np.testing.assert_allclose(late.p_world_com[:2], mid, atol=1e-6)
    np.testing.assert_allclose(late.v_world_com[:2], 0.0, atol=1e-6)
    # The ZMP is c - a / omega^2 of the closed form (finite differences of the CoM).
    h = 1e-5
    t = 1.7
    a = (ref.com(t + h) - 2 * ref.com(t) + ref.com(t - h)) / h**2
    np.testing.assert_allclose(ref.zmp(t), ref.com(t)[:2] - a[:2] / OMEGA**2, atol=1e-4)
    assert [ph.stance for ph in ref.phases] == ["double", "right", "double"]


def test_swing_starts_where_the_old_swing_was_and_lands_at_rest() -> None:
    v = (0.3, 0.0, 0.1)
    ref = _reference(t_lift=1.0, swing_z=0.03, v_swing=v)
    T0, v0 = ref.swing_pose(1.0 + 1e-9)
    np.testing.assert_allclose(T0[:3, 3], [0.0, 0.1, 0.03], atol=1e-6)
    np.testing.assert_allclose(v0, v, atol=1e-5)
    T1, v1 = ref.swing_pose(1.45 - 1e-9)
    np.testing.assert_allclose(T1[:3, 3], [0.25, 0.12, 0.0], atol=1e-6)
    np.testing.assert_allclose(v1, 0.0, atol=1e-5)
    # The velocity is the derivative of the position.
    h = 1e-6
    Ta, _ = ref.swing_pose(1.2 - h)
    Tb, vm = ref.swing_pose(1.2)
    np.testing.assert_allclose((Tb[:3, 3] - Ta[:3, 3]) / h, vm, atol=1e-4)


def test_standing_start_lifts_the_foot() -> None:
    ref = _reference()
    heights = [ref.swing_pose(t)[0][2, 3] for t in np.linspace(1.05, 1.45, 41)]
    assert max(heights) == pytest.approx(0.05, abs=1e-3)
    assert min(heights) >= -1e-9


def test_the_zmp_before_touchdown_is_the_one_given() -> None:
    """With ``p_world_zmp`` (the ankle's point) the reference ZMP is held there until
    touchdown and its capture point runs as ``p + (xi0 - p) e^{omega t}``."""
    p = np.array([0.08, -0.06])
    ref = RecoveryStepReference(
        t0=1.0,
        omega=OMEGA,
        p_world_com=[0.02, -0.01, 0.9],
        v_world_com=[0.4, 0.1, 0.0],
        com_height=0.88,
        stance=Footstep("right", _sole(0.0, -0.1)),
        T_world_swing=_sole(0.0, 0.1),
        v_world_swing=(0.0, 0.0, 0.0),
        p_world_landing=[0.25, 0.12],
        t_lift=1.0,
        t_touchdown=1.3,
        R_world_trunk=np.eye(3),
        foot_length=0.2,
        foot_width=0.12,
        foot_height=0.05,
        p_world_zmp=p,
    )
    xi0 = np.array([0.02, -0.01]) + np.array([0.4, 0.1]) / OMEGA
    for t in (1.0, 1.1, 1.29):
        np.testing.assert_allclose(ref.zmp(t), p, atol=1e-9)
        np.testing.assert_allclose(
            ref.dcm(t), p + (xi0 - p) * math.exp(OMEGA * (t - 1.0)), atol=1e-9
        )


@pytest.mark.parametrize("speed", [0.0, 0.1, 0.3])
def test_swing_lands_at_the_landing_speed_and_stays_above_the_floor(speed: float) -> None:
    """The sole reaches the landing point at the touchdown time, coming down at
    ``landing_speed`` (finite differences of the pose), never below the floor, and
    the reported velocity matches the pose's derivative."""
    ref = RecoveryStepReference(
        t0=1.0,
        omega=OMEGA,
        p_world_com=[0.0, 0.0],
        v_world_com=[0.3, 0.0],
        com_height=0.88,
        stance=Footstep("right", _sole(0.0, -0.1)),
        T_world_swing=_sole(0.0, 0.1),
        v_world_swing=np.zeros(3),
        p_world_landing=[0.2, 0.1],
        t_lift=1.0,
        t_touchdown=1.4,
        R_world_trunk=np.eye(3),
        foot_length=0.2,
        foot_width=0.12,
        foot_height=0.05,
        landing_speed=speed,
    )
    h = 1e-6
    T_end, v_end = ref.swing_pose(1.4 - h)
    np.testing.assert_allclose(T_end[:3, 3], [0.2, 0.1, 0.0], atol=1e-5)
    assert v_end[2] == pytest.approx(-speed, abs=1e-4)
    z_before = ref.swing_pose(1.4 - 2 * h)[0][2, 3]
    assert (T_end[2, 3] - z_before) / h == pytest.approx(-speed, abs=1e-3)
    for t in np.linspace(1.0, 1.4, 201):
        T, v = ref.swing_pose(float(t))
        assert T[2, 3] >= -1e-12
        if 1.0 < t < 1.4 - 1e-3:
            ahead = ref.swing_pose(float(t) + h)[0][:3, 3]
            np.testing.assert_allclose((ahead - T[:3, 3]) / h, v, atol=1e-3)


def test_the_support_polygons_are_the_soles_hulls() -> None:
    """Each phase's polygon is the hull of its soles' rectangles: the one
    SupportPolygon.of_feet builds (vertex for vertex), and the analytic one of a
    single sole (its four corners)."""
    from udewalk.planning.support_polygon import SupportPolygon

    ref = _reference()
    assert [p.stance for p in ref.phases] == ["double", "right", "double"]
    for phase in ref.phases:
        expected = SupportPolygon.of_feet([f.T_world_sole for f in phase.footsteps], 0.2, 0.12)
        np.testing.assert_array_equal(phase.polygon.vertices, expected.vertices)
    single = ref.phases[1].polygon
    corners = np.array([[-0.1, -0.16], [0.1, -0.16], [0.1, -0.04], [-0.1, -0.04]])
    np.testing.assert_allclose(single.vertices, corners, atol=1e-12)
    assert single.margin(np.array([0.0, -0.1])) == pytest.approx(0.06)


def test_a_phase_polygon_made_on_first_use_survives_copies() -> None:
    """The phases' polygons are made when first read; a copy, a pickle or a
    dataclasses.replace of a phase has the same polygon."""
    import copy
    import dataclasses
    import pickle

    phase = _reference().phases[-1]
    assert "polygon" not in vars(phase)  # not made yet
    for other in (
        copy.deepcopy(phase),
        pickle.loads(pickle.dumps(phase)),
        dataclasses.replace(phase, t_start=phase.t_start + 1.0),
    ):
        np.testing.assert_array_equal(other.polygon.vertices, phase.polygon.vertices)
    assert vars(phase)["polygon"] is phase.polygon  # made once, kept
    with pytest.raises(AttributeError):
        _ = phase.no_such_field
