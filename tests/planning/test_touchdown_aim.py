"""The step adjuster's touchdown aim: a step lands where the double support that
follows can hold the ZMP it needs (the capture point inside it, not on a sole too
narrow for it), against the analytic LIPM capture point and the recovery reference's
own ZMP after touchdown."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from udewalk.planning.footsteps import Footstep
from udewalk.planning.recovery_reference import RecoveryStepReference
from udewalk.planning.step_adjuster import StepAdjuster, StepAdjusterConfig

#: Landing within 1 mm of the analytic point (the QP meets its equality to ~1e-6 m).
TOLERANCE = 1e-3


def _stance(y: float) -> np.ndarray:
    T = np.eye(4)
    T[1, 3] = y
    return T


#: A G1-sized robot: its 17 x 5 cm sole, CoM height and sole spacing.
NARROW_LENGTH, NARROW_WIDTH, NARROW_Z_C, NARROW_SPACING = 0.17, 0.05, 0.674, 0.237


def _narrow_case(**changes: object) -> tuple[StepAdjuster, Any, np.ndarray, np.ndarray, float]:
    """A standing forward push on a narrow-soled robot: the left foot steps, the ZMP
    at the right sole's centre, a 0.3 s swing (the capture point runs 0.37 m out)."""
    omega = math.sqrt(9.81 / NARROW_Z_C)
    config = StepAdjusterConfig.for_robot(0.3, NARROW_WIDTH, NARROW_SPACING, **changes)
    adjuster = StepAdjuster(omega, config, NARROW_LENGTH, NARROW_WIDTH)
    stance = _stance(-NARROW_SPACING / 2)
    xi0 = np.array([0.03, 0.0])
    T = 0.3
    step = adjuster.adjust(0.0, xi0, stance, "left", [0.0, NARROW_SPACING / 2], T, (T, T))
    return adjuster, step, stance, xi0, T


def test_a_narrow_sole_lands_outboard_of_the_capture_point_by_the_analytic_amount() -> None:
    """Forward the capture point lands on the sole (``u = xi(T)``); sideways the step
    is wide (0.37 m) and the ZMP the double support needs after touchdown,
    ``xi + rho (xi - g)`` with ``g`` the feet's midpoint, would be 5.6 cm out of the
    landed sole's centre, beyond its 2.5 cm half-width: the foot lands outboard so
    that it is the capture region's half-width ``zeta`` out, ``(1 + rho) xi - (rho / 2)
    u - u = zeta`` in the stance frame."""
    adjuster, step, stance, xi0, T = _narrow_case()
    omega, rho = adjuster.omega, adjuster.config.dcm_convergence_ratio
    p = stance[:2, 3]
    xi_T = p + (xi0 - p) * math.exp(omega * T)  # the LIPM, ZMP held at the stance sole
    zeta = NARROW_WIDTH / 2 - adjuster.config.capture_margin
    u_y = ((1 + rho) * (xi_T[1] - p[1]) - zeta) / (1 + rho / 2) + p[1]
    assert step.status == "optimal" and step.captured and not step.clamped
    np.testing.assert_allclose(step.xi_touchdown, xi_T, atol=TOLERANCE)
    np.testing.assert_allclose(step.p_world_landing, [xi_T[0], u_y], atol=TOLERANCE)
    assert step.p_world_landing[1] - xi_T[1] > 0.03  # outboard, not on the capture point
    # The reference that follows needs, at touchdown, a ZMP inside the landed sole (its
    # capture region) and the capture point inside the double support.
    T_swing = _stance(NARROW_SPACING / 2)
    reference = RecoveryStepReference(
        t0=0.0,
        omega=omega,
        p_world_com=[xi0[0], xi0[1], NARROW_Z_C],
        v_world_com=[0.0, 0.0, 0.0],
        com_height=NARROW_Z_C,
        stance=Footstep("right", stance),
        T_world_swing=T_swing,
        v_world_swing=(0.0, 0.0, 0.0),
        p_world_landing=step.p_world_landing,
        t_lift=0.0,
        t_touchdown=T,
        R_world_trunk=np.eye(3),
        foot_length=NARROW_LENGTH,
        foot_width=NARROW_WIDTH,
        foot_height=0.04,
        convergence_ratio=rho,
    )
    # The reference's ZMP after touchdown, ``c - c'' / omega^2``, by finite differences.
    h = 1e-4
    c = [reference.sample(T + k * h).p_world_com[:2] for k in range(3)]
    zmp = c[1] - (c[2] - 2 * c[1] + c[0]) / (h * h) / omega**2
    assert zmp[1] - step.p_world_landing[1] == pytest.approx(zeta, abs=2e-3)
    assert reference.phases[-1].polygon.margin(xi_T) > NARROW_WIDTH / 2


def test_a_wide_sole_still_lands_on_the_capture_point() -> None:
    """The same push on a sole wide enough for the ZMP the double support needs (16 cm:
    ``(rho / 2) u`` = 5.6 cm within its 7 cm capture region): no outboard step."""
    omega = math.sqrt(9.81 / NARROW_Z_C)
    config = StepAdjusterConfig.for_robot(0.3, 0.16, NARROW_SPACING)
    adjuster = StepAdjuster(omega, config, NARROW_LENGTH, 0.16)
    stance = _stance(-NARROW_SPACING / 2)
    xi0 = np.array([0.03, 0.0])
    step = adjuster.adjust(0.0, xi0, stance, "left", [0.0, NARROW_SPACING / 2], 0.3, (0.3, 0.3))
    p = stance[:2, 3]
    np.testing.assert_allclose(
        step.p_world_landing, p + (xi0 - p) * math.exp(omega * 0.3), atol=TOLERANCE
    )


def test_a_margin_never_takes_more_than_half_a_narrow_sole() -> None:
    """``zmp_margin`` 3 cm on a 5 cm wide sole leaves half its 2.5 cm half-width to the
    ankle (1.25 cm), not nothing; on the long axis (8.5 cm) the 3 cm stand."""
    adjuster, *_ = _narrow_case(zmp_margin=0.03)
    np.testing.assert_allclose(adjuster.sole_room(0.03), [0.055, 0.0125], atol=1e-12)
    stance = _stance(-NARROW_SPACING / 2)
    zmp = adjuster.ankle_zmp([0.5, 0.5], stance)
    np.testing.assert_allclose(zmp, [0.055, -NARROW_SPACING / 2 + 0.0125], atol=1e-12)
