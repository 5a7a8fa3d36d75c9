"""The yaw-moment bound of a rectangular contact against corner forces in friction pyramids."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from udewalk.errors import InvalidParameterError
from udewalk.wholebody.contact_wrench import yaw_moment_bounds, yaw_moment_excess


def _corner_yaw_range(wrench, X, Y, mu):
    """min and max tau_z of four corner forces in pyramids that sum to ``wrench[:5]``.

    An LP over the 12 corner force components: independent of the closed form.
    """
    corners = [(sx * X, sy * Y) for sx in (1, -1) for sy in (1, -1)]
    # wrench rows (fx, fy, fz, tx, ty, tz) of each corner force (px, py, 0)
    A = np.zeros((6, 12))
    for i, (px, py) in enumerate(corners):
        fx, fy, fz = 3 * i, 3 * i + 1, 3 * i + 2
        A[0, fx] = A[1, fy] = A[2, fz] = 1.0
        A[3, fz] = py  # tau_x = py fz
        A[4, fz] = -px  # tau_y = -px fz
        A[5, fx], A[5, fy] = -py, px  # tau_z = px fy - py fx
    ub_rows = []
    for i in range(4):
        for k, s in ((0, 1), (0, -1), (1, 1), (1, -1)):  # s f_k - mu f_z <= 0
            row = np.zeros(12)
            row[3 * i + k], row[3 * i + 2] = s, -mu
            ub_rows.append(row)
        row = np.zeros(12)
        row[3 * i + 2] = -1.0
        ub_rows.append(row)
    A_ub, b_ub = np.array(ub_rows), np.zeros(len(ub_rows))
    bounds = [(None, None)] * 12
    out = []
    for sign in (1.0, -1.0):
        res = linprog(sign * A[5], A_ub=A_ub, b_ub=b_ub, A_eq=A[:5], b_eq=wrench[:5], bounds=bounds)
        if not res.success:
            return None
        out.append(sign * res.fun)
    return out[0], out[1]


@pytest.mark.parametrize("seed", range(40))
def test_bounds_equal_the_corner_forces_range(seed):
    rng = np.random.default_rng(seed)
    X, Y, mu = rng.uniform(0.03, 0.15), rng.uniform(0.02, 0.08), rng.uniform(0.3, 1.0)
    fz = rng.uniform(10.0, 900.0)
    # the rest of the wrench inside its own part of the cone
    fx, fy = rng.uniform(-0.6, 0.6, 2) * mu * fz
    tx, ty = rng.uniform(-0.6, 0.6) * Y * fz, rng.uniform(-0.6, 0.6) * X * fz
    wrench = np.array([fx, fy, fz, tx, ty, 0.0])
    lp = _corner_yaw_range(wrench, X, Y, mu)
    bounds = yaw_moment_bounds(wrench, X, Y, mu)
    if lp is None:  # no corner forces give the rest: the closed form says so too
        assert bounds.tau_min > bounds.tau_max
        return
    np.testing.assert_allclose(bounds, lp, rtol=1e-6, atol=1e-6 * fz)


def test_an_unloaded_sole_transmits_no_yaw_moment():
    assert yaw_moment_bounds([0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.1, 0.06, 0.8) == (0.0, 0.0)
    # What PlaCo asked of Talos' unloaded right sole in a 300 N lateral push: 25 N m.
    assert yaw_moment_excess([0.0, 0.0, 0.0, 0.0, 0.0, -25.0], 0.1, 0.06, 0.8) == 25.0
    # Pure normal load: mu (X + Y) f_z either way.
    b = yaw_moment_bounds([0.0, 0.0, 500.0, 0.0, 0.0, 0.0], 0.1, 0.05, 0.5)
    assert b == pytest.approx((-37.5, 37.5))
    assert yaw_moment_excess([0.0, 0.0, 500.0, 0.0, 0.0, 30.0], 0.1, 0.05, 0.5) == 0.0


def test_bad_input_names_the_parameter():
    with pytest.raises(InvalidParameterError, match="half_width"):
        yaw_moment_bounds(np.zeros(6), 0.1, 0.0, 0.8)


@pytest.mark.slow
def test_the_qp_asks_no_unloaded_sole_for_more_yaw_moment_than_it_can_give():
    """Talos, 300 N x 0.1 s lateral push, no stepping: the far sole is unloaded for ~0.3 s.

    Without the bound PlaCo asked that sole (f_z = 0) for up to 50 N m of yaw moment,
    it spun 0.45 rad on the floor and the robot fell. Every tick's QP wrench of an
    unloaded sole (< 10 % of the weight) now lies within the sole rectangle's bound
    (up to the re-solve tolerance), and the sole's yaw stays within 0.1 rad.
    """
    import pinocchio as pin

    from udewalk.experiments.push import PushSetup, run_push
    from udewalk.robots import load_robot
    from udewalk.wholebody import id as idm

    excess: list[float] = []  # of the unloaded soles' QP wrenches [N m]
    original = idm.InverseDynamicsController._solve_loaded

    def recording(self, *args, **kwargs):
        command = original(self, *args, **kwargs)
        X, Y, mu = 0.5 * self.sole.length, 0.5 * self.sole.width, self.gains.friction
        for wrench in command.wrenches.values():
            if wrench[2] < self._unloaded_force:
                excess.append(yaw_moment_excess(wrench, X, Y, mu))
        return command

    setup = PushSetup(
        robot="talos",
        force=300.0,
        direction_deg=90.0,
        duration=0.1,
        stepping=False,
        hold_time=1.0,
        recovery=2.0,
    )
    mp = pytest.MonkeyPatch()
    mp.setattr(idm.InverseDynamicsController, "_solve_loaded", recording)
    try:
        result = run_push(setup, robot=load_robot("talos"), record=True)
    finally:
        mp.undo()
    assert result.outcome == "recovered", result.failure
    # the far sole is unloaded for ~0.3 s; 1e-3 of mu (X + Y) m g is ~0.13 N m on
    # Talos (before the bound: 50 N m)
    assert len(excess) > 100 and max(excess) <= 0.2
    assert result.recording is not None
    soles = result.recording.arrays["T_world_soles"]  # ground truth, (ticks, foot, 4, 4)
    yaw = [abs(pin.rpy.matrixToRpy(T[1][:3, :3])[2]) for T in soles]
    assert max(yaw) < 0.1
