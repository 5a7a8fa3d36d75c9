"""The yaw moment of a loaded sole: the CoP rectangle that can transmit it, and a walk."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.wholebody.contact_wrench import yaw_moment_excess
from udewalk.wholebody.id import yaw_holding_cop_scale


def _with_cop(wrench, cop):
    """``wrench`` with its CoP moved to ``cop`` (sole frame) at the same force and yaw moment."""
    fz = wrench[2]
    return np.array([wrench[0], wrench[1], fz, cop[1] * fz, -cop[0] * fz, wrench[5]])


@pytest.mark.parametrize("seed", range(30))
def test_every_cop_of_the_scaled_rectangle_transmits_the_yaw_moment(seed):
    """At any CoP of the ``s``-scaled rectangle (its corners are the worst) the sole's
    contact wrench cone (checked against four corner forces in friction pyramids in
    test_contact_wrench.py) holds the wrench's yaw moment and tangential force."""
    rng = np.random.default_rng(seed)
    X, Y, mu = rng.uniform(0.03, 0.15), rng.uniform(0.02, 0.08), rng.uniform(0.3, 1.0)
    fz = rng.uniform(10.0, 900.0)
    fx, fy = rng.uniform(-0.2, 0.2, 2) * mu * fz
    tz = rng.uniform(-0.5, 0.5) * mu * (X + Y) * fz
    wrench = np.array([fx, fy, fz, 0.0, 0.0, tz])
    s = yaw_holding_cop_scale(wrench, X, Y, mu)
    assert 0.3 <= s <= 1.0  # |tau_z| <= 0.5 and the tangential terms <= 0.2 of mu (X + Y) f_z
    for cx in (-1.0, 0.0, 1.0):
        for cy in (-1.0, 0.0, 1.0):
            moved = _with_cop(wrench, (cx * s * X, cy * s * Y))
            assert yaw_moment_excess(moved, X, Y, mu) <= 1e-9 * fz


def test_the_scale_is_tight_without_tangential_force():
    """No tangential force: the yaw bound at the corner ``(s X, s Y)`` is exactly
    ``mu (1 - s) (X + Y) f_z``, so a slightly larger rectangle's corner cannot hold it."""
    X, Y, mu, fz = 0.11, 0.067, 0.8, 434.0
    tz = 16.5  # what the QP asked of Talos' right sole in the 300 N forward push
    wrench = np.array([0.0, 0.0, fz, 0.0, 0.0, tz])
    s = yaw_holding_cop_scale(wrench, X, Y, mu)
    assert s == pytest.approx(1.0 - tz / (mu * (X + Y) * fz))
    assert 0.6 < s < 0.9  # the QP's own rectangle (0.9) cannot hold it at its corner
    corner = _with_cop(wrench, (s * X, s * Y))
    assert yaw_moment_excess(corner, X, Y, mu) == pytest.approx(0.0, abs=1e-9)
    beyond = _with_cop(wrench, (1.02 * s * X, 1.02 * s * Y))
    assert yaw_moment_excess(beyond, X, Y, mu) > 0.0
    assert yaw_holding_cop_scale(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), X, Y, mu) == -np.inf


def _talos_push_without_stepping(force: float, direction: float, phase: str) -> dict:
    """The summary of a 0.1 s trunk push on Talos (UDE+SFC, MuJoCo), stepping off."""
    from udewalk.experiments.push import PushSetup, run_push

    setup = PushSetup(
        robot="talos",
        controller="ude-sfc",
        force=force,
        direction_deg=direction,
        duration=0.1,
        phase=phase,
        stepping=False,
    )
    return run_push(setup).to_dict()


@pytest.mark.slow
def test_a_forward_walking_push_does_not_pivot_the_soles_about_their_corners():
    """Talos, 300 N x 0.1 s forward at mid single support, stepping off. The saturated
    CoM command put both soles' CoP at a corner in the next double support, the QP asked
    them for 10-20 N m of yaw moment against bounds of 1-8 N m, and they pivoted about
    their corners (0.63 rad; the right sole's centre moved 7.9 cm) and the robot fell.
    A sole held by friction does not move: slip within MuJoCo's soft-contact creep."""
    summary = _talos_push_without_stepping(300.0, 0.0, "walking")
    assert summary["outcome"] == "recovered"
    assert summary["max_foot_slip_m"] < 0.01
    assert summary["max_foot_yaw_slip_rad"] < 0.1


def test_the_smallest_yaw_rectangle_is_validated():
    from udewalk.errors import InvalidParameterError
    from udewalk.wholebody.id import InverseDynamicsGains

    with pytest.raises(InvalidParameterError, match="yaw_cop_scale_min"):
        InverseDynamicsGains(yaw_cop_scale_min=0.95)  # beyond cop_scale (0.9)
    with pytest.raises(InvalidParameterError, match="yaw_cop_scale_min"):
        InverseDynamicsGains(yaw_cop_scale_min=0.0)
    assert InverseDynamicsGains().yaw_cop_scale_min <= InverseDynamicsGains().cop_scale


@pytest.mark.slow
def test_a_lateral_standing_push_below_the_ankle_bound_is_held_by_the_ankle():
    """Talos standing, 425 N x 0.1 s at 90 deg, stepping off: 0.92 of the exact
    double-support ankle bound (460.7 N), so the ankle alone holds it. The push loads
    the near sole alone; its CoP sits at the outer edge. Shrinking that sole's CoP
    rectangle for the yaw moment (as for two loaded soles) took the lateral ankle
    torque away: 425-450 N then ended not settled, a sole spinning 0.76-1.8 rad."""
    summary = _talos_push_without_stepping(425.0, 90.0, "standing")
    assert summary["capture_point_bound"]["exact"] > 425.0
    assert summary["outcome"] == "recovered"
    assert summary["max_foot_yaw_error_rad"] < 0.2
    assert summary["min_leg_distance_m"] > 0.0
