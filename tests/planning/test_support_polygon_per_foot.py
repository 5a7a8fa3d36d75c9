"""Feet whose rectangles differ: support polygons, the ZMP check, the capture-point
margin and the CoP check each use every sole's own rectangle (issue 15)."""

import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.metrics.balance import dcm_margin
from udewalk.metrics.walk_metrics import SoleGeometry, dynamics_summary
from udewalk.planning import (
    Footstep,
    FootstepPlan,
    SupportPhase,
    SupportPolygon,
    WalkReference,
    check_zmp_in_support,
)
from udewalk.robots import FootRectangle

# Left: 0.2 x 0.12 m, 1 cm toward its outside (+y); right: 0.24 x 0.12 m, 3 cm
# ahead and 1 cm toward its outside (-y). Soles at y = +-0.1, not turned.
LEFT_RECT = FootRectangle(0.2, 0.12, (0.0, 0.01))
RIGHT_RECT = FootRectangle(0.24, 0.12, (0.03, -0.01))
Y_SOLE = 0.1


def _T(x: float, y: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, 3] = [x, y]
    return T


T_LEFT, T_RIGHT = _T(0.0, Y_SOLE), _T(0.0, -Y_SOLE)


def test_hull_of_two_different_feet_has_the_analytic_vertices():
    # Left sole: x in [-0.1, 0.1], y in [0.05, 0.17]; right: x in [-0.09, 0.15],
    # y in [-0.17, -0.05]. Their hull drops the left's front-inner corner (0.1, 0.05)
    # and the right's back-inner corner (-0.09, -0.05).
    poly = SupportPolygon.of_soles([T_LEFT, T_RIGHT], [LEFT_RECT, RIGHT_RECT])
    expected = {
        (-0.09, -0.17),
        (0.15, -0.17),
        (0.15, -0.05),
        (0.1, 0.17),
        (-0.1, 0.17),
        (-0.1, 0.05),
    }
    assert {tuple(np.round(v, 12) + 0.0) for v in poly.vertices} == expected
    same = SupportPolygon.of_feet(
        [T_LEFT, T_RIGHT], (0.2, 0.24), (0.12, 0.12), [(0.0, 0.01), (0.03, -0.01)]
    )
    np.testing.assert_array_equal(same.vertices, poly.vertices)
    right = SupportPolygon.of_soles([T_RIGHT], [RIGHT_RECT])
    np.testing.assert_allclose(right.vertices.min(axis=0), [-0.09, -0.17], atol=1e-15)
    np.testing.assert_allclose(right.vertices.max(axis=0), [0.15, -0.05], atol=1e-15)


def test_per_sole_arguments_must_match_the_soles():
    with pytest.raises(InvalidParameterError, match="one per sole"):
        SupportPolygon.of_feet([T_LEFT, T_RIGHT], (0.2, 0.2, 0.2), 0.1)
    with pytest.raises(InvalidParameterError, match="offset"):
        SupportPolygon.of_feet([T_LEFT, T_RIGHT], 0.2, 0.1, [(0.0, 0.0)] * 3)
    with pytest.raises(InvalidParameterError, match="rectangles"):
        SupportPolygon.of_soles([T_LEFT, T_RIGHT], [LEFT_RECT])


def test_capture_point_margin_uses_each_soles_rectangle():
    # CoM at rest (xi = c) 1 cm inside the right foot's outer edge y = -0.17.
    c = np.array([0.0, -0.16, 0.8])
    both = dcm_margin(
        c, np.zeros(3), [T_LEFT, T_RIGHT], (0.2, 0.24), (0.12, 0.12),
        offset=[(0.0, 0.01), (0.03, -0.01)],
    )  # fmt: skip
    assert both == pytest.approx(0.01, abs=1e-12)
    # One rectangle for both (the left's, 1 cm toward +y) puts the right foot's
    # outer edge at -0.15: the capture point 1 cm outside.
    assert dcm_margin(c, np.zeros(3), [T_LEFT, T_RIGHT], 0.2, 0.12, offset=(0.0, 0.01)) == (
        pytest.approx(-0.01, abs=1e-12)
    )
    # Right sole alone, xi 2 cm ahead of its front edge x = 0.15.
    ahead = dcm_margin(
        np.array([0.17, -0.11, 0.8]), np.zeros(3), [T_RIGHT], [0.24], [0.12],
        offset=[(0.03, -0.01)],
    )  # fmt: skip
    assert ahead == pytest.approx(-0.02, abs=1e-12)


class _Reference(WalkReference):
    """Double support [0, 1), right stance [1, 2]; the ZMP a given function."""

    def __init__(self, zmp) -> None:
        left, right = Footstep("left", T_LEFT), Footstep("right", T_RIGHT)
        planner = 0.18, 0.1  # what a planner taking one centred rectangle would use
        phases = (
            SupportPhase(
                0.0,
                1.0,
                "double",
                (left, right),
                SupportPolygon.of_feet([T_LEFT, T_RIGHT], *planner),
            ),
            SupportPhase(1.0, 2.0, "right", (right,), SupportPolygon.of_feet([T_RIGHT], *planner)),
        )
        super().__init__(phases, FootstepPlan((left, right), 0.0), 3.0, 0.01, *planner)
        self._zmp = zmp

    def com(self, t):
        return np.array([*self._zmp(t), 0.8])

    def zmp(self, t):
        return np.asarray(self._zmp(t), dtype=float)

    def sample(self, t):  # pragma: no cover (not used by the check)
        raise NotImplementedError


def test_zmp_check_against_each_feet_own_rectangle():
    # In right stance the ZMP sits 12 cm ahead of the right sole: outside the
    # planner's 0.18 m rectangle (edge 0.09), inside the right foot's (edge 0.15).
    ref = _Reference(lambda t: (0.12, -0.1) if t >= 1.0 else (0.0, 0.0))
    planner = check_zmp_in_support(ref, check_dt=0.01)
    assert planner.min_margin == pytest.approx(-0.03, abs=1e-9) and not planner.ok
    own = check_zmp_in_support(
        ref, check_dt=0.01, rectangles={"left": LEFT_RECT, "right": RIGHT_RECT}
    )
    # Right stance: 3 cm from the right foot's front edge (x = 0.15), 5 cm from its
    # inner side; double support: the origin ~9.8 cm inside the hull of both feet.
    assert own.ok and own.min_margin == pytest.approx(0.03, abs=1e-9)
    assert own.t_worst >= 1.0


def test_cop_check_per_foot():
    n = 2
    cop = np.zeros((n, 2, 2))
    cop[:, 1] = [0.0, -0.065]  # right CoP 6.5 cm to its outside (-y)
    arrays = {
        "tau": np.zeros((n, 1)),
        "tau_limit": np.array([1.0]),
        "contact_force": np.tile([0.0, 0.0, 50.0], (n, 2, 1)),
        "cop_in_sole": cop,
        "touching": np.ones((n, 2), dtype=bool),
        "push_force": np.zeros((n, 3)),
        "ctrl_time": np.full(n, 2e-4),
        "plant_time": np.full(n, 1e-4),
        "friction": np.array(0.8),
    }
    common = dict(
        t=np.arange(n) * 1e-3, d_hat=np.zeros((n, 2)), mass=3.0, joint_names=("a",),
        pushes=(), loop_wall=0.02, dt=1e-3, estimates_disturbance=False,
    )  # fmt: skip
    narrow = SoleGeometry(0.2, 0.12)  # the right edge at -0.06: 5 mm outside
    one = dynamics_summary(arrays, sole=narrow, **common)
    assert one["cop_outside_sole_ticks"] == n
    assert one["cop_min_margin_m"] == pytest.approx(-0.005, abs=1e-12)
    own = (narrow, SoleGeometry(0.24, 0.12, (0.03, -0.01)))  # right edge at -0.07
    per_foot = dynamics_summary(arrays, sole=own, **common)
    assert per_foot["cop_outside_sole_ticks"] == 0
    assert per_foot["cop_min_margin_m"] == pytest.approx(0.005, abs=1e-12)
    assert math.isfinite(per_foot["cop_min_margin_m"])


class _SampledReference(_Reference):
    """:class:`_Reference` at rest: the CoM 0.8 m over the ZMP."""

    def sample(self, t):
        from udewalk.planning import ReferenceSample

        zmp = self.zmp(t)
        return ReferenceSample(
            t=t,
            p_world_com=np.array([*zmp, 0.8]),
            v_world_com=np.zeros(3),
            a_world_com=np.zeros(3),
            p_world_zmp=zmp,
            T_world_left=T_LEFT,
            T_world_right=T_RIGHT,
            R_world_trunk=np.eye(3),
            phase=self.phase_at(t),
        )


@pytest.mark.parametrize(
    ("direction", "d_planner", "d_own"),
    [(-90.0, 0.05, 0.07), (0.0, 0.09, 0.15), (180.0, 0.09, 0.09)],  # right, forward, back
)
def test_walking_push_bound_from_the_stance_foots_own_edge(direction, d_planner, d_own):
    from udewalk.metrics.capture_bounds import walking_push_bounds

    # Right stance, the planned ZMP at the right sole frame: the planner's 0.18 x 0.1
    # rectangle has its edges 9 cm ahead and behind, 5 cm to the right; the right
    # foot's own (0.24 x 0.12, 3 cm ahead, 1 cm outside) 15 cm ahead, 9 cm behind,
    # 7 cm to the right.
    ref = _SampledReference(lambda t: (0.0, -Y_SOLE))
    mass, T = 30.0, 0.1
    planner = walking_push_bounds(ref, mass, 1.5, direction, T)
    own = walking_push_bounds(
        ref, mass, 1.5, direction, T, rectangles={"left": LEFT_RECT, "right": RIGHT_RECT}
    )
    assert planner.support == own.support == "single"
    assert planner.edge_distance == pytest.approx(d_planner, abs=1e-12)
    assert own.edge_distance == pytest.approx(d_own, abs=1e-12)
    w = math.sqrt(9.81 / 0.8)
    assert own.omega == pytest.approx(w, rel=1e-3)
    expected = mass * own.omega**2 * d_own / (1.0 - math.exp(-own.omega * T))
    assert own.exact_at_com == pytest.approx(expected, rel=1e-12)


def test_sole_rectangles_give_of_feet_polygon_bit_for_bit():
    from udewalk.planning.support_polygon import SoleRectangles, SupportPolygon

    rng = np.random.default_rng(5)
    rectangles = SoleRectangles([0.2, 0.18], [0.1, 0.11], [(0.01, 0.0), (0.0, -0.005)])
    for _ in range(50):
        frames = []
        for k in range(2):
            yaw = rng.normal(0.0, 0.4)
            T = np.eye(4)
            T[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
            T[:2, 3] = rng.normal(0.0, 0.1), 0.1 if k == 0 else -0.1
            frames.append(T)
        fast = rectangles.of(frames, [0, 1])
        slow = SupportPolygon.of_feet(
            frames, [0.2, 0.18], [0.1, 0.11], [(0.01, 0.0), (0.0, -0.005)]
        )
        assert np.array_equal(fast.vertices, slow.vertices)
        assert fast._half_planes == slow._half_planes and fast._edges == slow._edges
        assert np.array_equal(fast._normals, slow._normals)
    bad = np.eye(4)
    bad[0, 3] = np.nan
    with pytest.raises(InvalidParameterError):
        rectangles.of([bad], [0])
