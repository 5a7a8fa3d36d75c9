"""Foot yaw against the planned footsteps and within each contact (constructed data)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from udewalk.errors import ShapeError
from udewalk.metrics.walk_metrics import FOOT_YAW_KEYS, foot_yaw_metrics
from udewalk.planning import Footstep, FootstepPlan, SupportPhase, SupportPolygon, WalkReference

LENGTH, WIDTH = 0.2, 0.1


def _T(x: float, y: float, yaw: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    T[:2, 3] = [x, y]
    return T


LEFT = Footstep("left", _T(0.0, 0.1))
RIGHT = Footstep("right", _T(0.0, -0.1))
STEP = Footstep("left", _T(0.2, 0.1, 0.3))  # the left foot lands turned 0.3 rad


def _polygon(*feet: Footstep) -> SupportPolygon:
    return SupportPolygon.of_feet([f.T_world_sole for f in feet], LENGTH, WIDTH)


class _Plan(WalkReference):
    """Double [0, 1), right [1, 2), double [2, 3] with the left foot at STEP."""

    def __init__(self, phases: tuple[SupportPhase, ...] | None = None) -> None:
        phases = phases or (
            SupportPhase(0.0, 1.0, "double", (LEFT, RIGHT), _polygon(LEFT, RIGHT)),
            SupportPhase(1.0, 2.0, "right", (RIGHT,), _polygon(RIGHT)),
            SupportPhase(2.0, 3.0, "double", (RIGHT, STEP), _polygon(RIGHT, STEP)),
        )
        plan = FootstepPlan((LEFT, RIGHT, STEP, Footstep("right", _T(0.2, -0.1, 0.3))), 0.2)
        super().__init__(phases, plan, omega=3.0, sample_dt=0.05, foot_length=LENGTH,
                         foot_width=WIDTH)  # fmt: skip

    def com(self, t):  # noqa: ANN001, ANN201 (not used)
        raise NotImplementedError

    def zmp(self, t):  # noqa: ANN001, ANN201
        raise NotImplementedError

    def sample(self, t):  # noqa: ANN001, ANN201
        raise NotImplementedError


def _walk(dt: float = 0.01) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The plan walked exactly: the left foot swings over [1, 2) turning 0 -> 0.3 rad."""
    t = np.arange(0.0, 3.0 + dt / 2, dt)
    soles = np.empty((len(t), 2, 4, 4))
    contact = np.ones((len(t), 2), dtype=bool)
    for k, s in enumerate(t):
        u = min(max(s - 1.0, 0.0), 1.0)
        soles[k, 0] = _T(0.2 * u, 0.1, 0.3 * u)
        soles[k, 1] = RIGHT.T_world_sole
    contact[(t >= 1.0) & (t < 2.0), 0] = False
    return t, soles, contact


def test_a_walk_on_its_footsteps_has_no_yaw_error_or_slip() -> None:
    t, soles, contact = _walk()
    metrics = foot_yaw_metrics(t, soles, contact, _Plan())
    assert set(metrics) == set(FOOT_YAW_KEYS)
    assert metrics["max_foot_yaw_error_rad"] == pytest.approx(0.0, abs=1e-12)
    assert metrics["max_foot_yaw_slip_rad"] == pytest.approx(0.0, abs=1e-12)


def test_a_foot_that_lands_short_of_its_turn_and_twists_on_the_floor() -> None:
    """The left foot lands at 0.25 rad (planned 0.3: error 0.05) and twists on to 0.32
    while in contact (slip 0.07 from its touchdown yaw; error then 0.02). The swing
    itself (the plan has the foot in the air) and a right foot twisted 0.04 rad while
    standing (error and slip 0.04) are judged too: the largest error is the left's."""
    t, soles, contact = _walk()
    after = t >= 2.0
    yaw = np.linspace(0.25, 0.32, np.count_nonzero(after))
    soles[after, 0] = [_T(0.2, 0.1, y) for y in yaw]
    soles[t < 0.5, 1] = _T(0.0, -0.1, -0.04)
    soles[(t >= 0.5) & (t < 1.0), 1] = _T(0.0, -0.1, -0.04)
    metrics = foot_yaw_metrics(t, soles, contact, _Plan())
    assert metrics["max_foot_yaw_error_rad"] == pytest.approx(0.05, abs=1e-9)
    assert metrics["max_foot_yaw_error_foot"] == "left"
    assert metrics["max_foot_yaw_slip_rad"] == pytest.approx(0.07, abs=1e-9)
    # the right foot turned back to its footstep at 1.0 s: a slip of 0.04 in its contact
    only_right = foot_yaw_metrics(t, soles, contact & np.array([False, True]), _Plan())
    assert only_right["max_foot_yaw_error_rad"] == pytest.approx(0.04, abs=1e-9)
    assert only_right["max_foot_yaw_slip_rad"] == pytest.approx(0.04, abs=1e-9)


def test_a_foot_down_where_the_plan_swings_it_and_angles_across_pi() -> None:
    """An early touchdown (in contact during the planned swing) is not compared with a
    footstep; yaws are wrapped: a sole at -pi + 0.01 on a footstep at pi - 0.01 is
    0.02 rad off, not 2 pi."""
    t, soles, contact = _walk()
    swing = (t >= 1.0) & (t < 2.0)
    contact[swing, 0] = True  # the swing's yaw differs from both footsteps by up to 0.3
    metrics = foot_yaw_metrics(t, soles, contact, _Plan())
    assert metrics["max_foot_yaw_error_rad"] == pytest.approx(0.0, abs=1e-12)
    assert metrics["max_foot_yaw_slip_rad"] == pytest.approx(0.3, abs=1e-9)  # one contact
    t2 = np.array([0.0, 0.5])
    wrapped = np.stack([np.stack([_T(0, 0.1, -math.pi + 0.01), _T(0, -0.1)])] * 2)
    flipped = Footstep("left", _T(0.0, 0.1, math.pi - 0.01))
    plan = _Plan((SupportPhase(0.0, 1.0, "double", (flipped, RIGHT), _polygon(LEFT, RIGHT)),))
    near = foot_yaw_metrics(t2, wrapped, np.ones((2, 2), dtype=bool), plan)
    assert near["max_foot_yaw_error_rad"] == pytest.approx(0.02, abs=1e-9)


def test_no_plan_no_contact_and_bad_shapes() -> None:
    t, soles, contact = _walk()
    no_plan = foot_yaw_metrics(t, soles, contact, None)
    assert no_plan["max_foot_yaw_error_rad"] is None
    assert no_plan["max_foot_yaw_slip_rad"] == pytest.approx(0.0, abs=1e-12)
    airborne = foot_yaw_metrics(t, soles, np.zeros_like(contact), _Plan())
    assert set(airborne.values()) == {None}
    with pytest.raises(ShapeError, match="feet_in_contact"):
        foot_yaw_metrics(t, soles, contact[:, :1], _Plan())


def test_a_recovery_swing_the_controller_followed_is_not_judged_against_the_plan() -> None:
    """The plan stands on both feet over [0, 1); a recovery step swings the right foot
    over [0.5, 0.7) (recorded support: left), scuffing the floor turned 0.14 rad. Only
    with the followed support the scuff is left out of the error (the slip of each
    short contact stays ~0)."""
    t, soles, contact = _walk()
    scuff = (t >= 0.5) & (t < 0.7)
    soles[scuff, 1] = _T(0.0, -0.1, -0.14)
    support = np.zeros(len(t), dtype=np.int8)
    support[(t >= 1.0) & (t < 2.0)] = 2  # the plan's right single support
    support[scuff] = 1
    against_plan = foot_yaw_metrics(t, soles, contact, _Plan())
    assert against_plan["max_foot_yaw_error_rad"] == pytest.approx(0.14, abs=1e-9)
    contact[scuff, 1] = False
    contact[np.flatnonzero(scuff)[2::5], 1] = True  # single-tick touches in the swing
    followed = foot_yaw_metrics(t, soles, contact, _Plan(), support)
    assert followed["max_foot_yaw_error_rad"] == pytest.approx(0.0, abs=1e-12)
    assert followed["max_foot_yaw_slip_rad"] == pytest.approx(0.0, abs=1e-12)
    unfollowed = foot_yaw_metrics(t, soles, contact, _Plan())
    assert unfollowed["max_foot_yaw_error_rad"] == pytest.approx(0.14, abs=1e-9)
