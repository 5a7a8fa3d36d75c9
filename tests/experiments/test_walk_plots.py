"""Pieces of the walk plots checked on constructed data."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from udewalk.experiments.walk_plots import _contact_switches, _roll_pitch_yaw


def test_roll_pitch_yaw_matches_pinocchio() -> None:
    rng = np.random.default_rng(3)
    rpys = rng.uniform([-1.0, -1.2, -3.0], [1.0, 1.2, 3.0], size=(20, 3))
    quats = np.array([pin.Quaternion(pin.rpy.rpyToMatrix(*r)).coeffs() for r in rpys])  # xyzw
    np.testing.assert_allclose(_roll_pitch_yaw(quats), rpys, atol=1e-9)


def test_contact_switches_are_the_ticks_a_foot_changes() -> None:
    t = np.arange(6) * 0.1
    contact = np.array([[1, 1], [1, 0], [1, 0], [1, 1], [0, 1], [0, 1]], dtype=bool)
    switches = _contact_switches({"t": t, "feet_in_contact": contact})
    np.testing.assert_allclose(switches, [0.1, 0.3, 0.4])


def test_the_cop_of_an_almost_unloaded_foot_is_not_drawn() -> None:
    from udewalk.experiments.walk_plots import loaded_cop

    force = np.zeros((3, 2, 3))
    force[:, 0, 2] = [800.0, 30.0, 50.0]  # left: loaded, 3.75 % of the peak, 6.25 %
    force[:, 1, 2] = [0.5, 400.0, 0.0]  # right: under 1 N, loaded, none
    cop = np.arange(12, dtype=float).reshape(3, 2, 2)
    shown = loaded_cop(force, cop)
    drawn = np.isfinite(shown[:, :, 0])
    np.testing.assert_array_equal(drawn, [[True, False], [False, True], [True, False]])
    np.testing.assert_array_equal(shown[drawn], cop[drawn])


def test_the_top_view_frames_the_feet_and_the_com_not_a_fallen_robots_zmp() -> None:
    from udewalk.experiments.saved_run import GeometryFootstep, WalkGeometry
    from udewalk.experiments.walk_plots import TOP_VIEW_MARGIN, _top_view_extent

    corners = np.array([[0.1, -0.05], [0.1, 0.05], [-0.1, 0.05], [-0.1, -0.05]])
    feet = (GeometryFootstep("left", np.eye(4), corners + [0.0, 0.1]),)
    com = np.array([[0.0, 0.0, 0.8], [0.5, -0.3, 0.2], [np.nan, np.nan, np.nan]])
    extent = _top_view_extent(WalkGeometry((), feet), com, ())
    m = TOP_VIEW_MARGIN
    np.testing.assert_allclose(extent, [[-0.1 - m, -0.3 - m], [0.5 + m, 0.15 + m]])
    assert _top_view_extent(WalkGeometry((), ()), np.full((2, 3), np.nan), ()) is None
