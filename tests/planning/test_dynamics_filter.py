"""Dynamics filter: the LIPM correction against analytic solutions, on a toy walk."""

from __future__ import annotations

import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.planning import (
    CorrectedWalkReference,
    DynamicsFilterSettings,
    Footstep,
    FootstepPlan,
    PlacoWalkPlanner,
    ReferenceSample,
    SupportPhase,
    SupportPolygon,
    WalkReference,
    dynamics_filter,
    shrink,
    support_violation,
    zmp_error_correction,
)
from udewalk.walking.whole_body_pass import whole_body_pass

OMEGA = math.sqrt(9.81 / 0.8)
DT = 1e-3


def sole(x: float, y: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, 3] = (x, y)
    return T


class StandingToy(WalkReference):
    """A 2 s double support on two 0.1 x 0.06 m soles at y = +-0.05, CoM at rest at 0."""

    def __init__(self) -> None:
        feet = (Footstep("left", sole(0.0, 0.05)), Footstep("right", sole(0.0, -0.05)))
        polygon = SupportPolygon.of_feet([f.T_world_sole for f in feet], 0.1, 0.06)
        phase = SupportPhase(0.0, 2.0, "double", feet, polygon)
        plan = FootstepPlan((feet[0], feet[1], Footstep("left", sole(0.0, 0.05))), 0.0)
        super().__init__((phase,), plan, OMEGA, 0.05, 0.1, 0.06)

    def com(self, t: float) -> np.ndarray:
        return np.array([0.0, 0.0, 0.8])

    def zmp(self, t: float) -> np.ndarray:
        return np.zeros(2)

    def sample(self, t: float) -> ReferenceSample:
        return ReferenceSample(
            t, self.com(t), np.zeros(3), np.zeros(3), np.zeros(2), sole(0, 0.05), sole(0, -0.05),
            np.eye(3), self.phases[0],
        )  # fmt: skip


def bump(t: np.ndarray, center: float, width: float) -> np.ndarray:
    """A smooth bump of height 1 and support ``[center - width, center + width]``."""
    s = np.clip((t - center) / width, -1.0, 1.0)
    return np.cos(0.5 * math.pi * s) ** 2


def test_correction_solves_the_lipm_equation_with_a_bounded_solution() -> None:
    t = np.arange(0.0, 20.0, DT)
    W = 2.0
    # Ramped in over [0, 2] s and out over [18, 20] s, steady in between.
    window = np.clip(np.minimum(t, 20.0 - t) / 2.0, 0.0, 1.0)
    window = window * window * (3.0 - 2.0 * window)
    e = np.stack([0.01 * np.sin(W * t) * window, np.zeros_like(t)], axis=1)
    c = zmp_error_correction(e, OMEGA, DT)
    # v and a are the derivatives of p (independent of the recursion's formulas).
    np.testing.assert_allclose(np.gradient(c.p[:, 0], DT)[1:-1], c.v[1:-1, 0], atol=1e-7)
    np.testing.assert_allclose(np.gradient(c.v[:, 0], DT)[1:-1], c.a[1:-1, 0], atol=2e-6)
    # The LIPM ZMP of the correction cancels the error.
    np.testing.assert_allclose(c.p - c.a / OMEGA**2, -e, atol=1e-9)
    # Steady sinusoid: dc = -e / (1 + W^2 / omega^2), no divergent part.
    middle = slice(8000, 12000)
    np.testing.assert_allclose(c.p[middle, 0], -e[middle, 0] / (1 + W**2 / OMEGA**2), atol=2e-5)
    # The kernel (omega / 2) exp(-omega |t|) has unit integral: |dc| <= max |e|.
    assert np.abs(c.p).max() <= np.abs(e).max()


def test_shrink_and_violation_of_a_rectangle() -> None:
    square = SupportPolygon(np.array([[-0.1, -0.05], [0.1, -0.05], [0.1, 0.05], [-0.1, 0.05]]))
    small = shrink(square, 0.01)
    np.testing.assert_allclose(
        np.sort(small.vertices, axis=0),
        [[-0.09, -0.04], [-0.09, -0.04], [0.09, 0.04], [0.09, 0.04]],
    )
    with pytest.raises(InvalidParameterError, match="margin"):
        shrink(square, 0.06)
    toy = StandingToy()
    zmp = np.array([[0.0, 0.0], [0.07, 0.0], [0.0, -0.09]])
    violation = support_violation(toy, [0.1, 0.2, 0.3], zmp, margin=0.01)
    # The toy's hull spans x in [-0.05, 0.05], y in [-0.08, 0.08]; shrunk by 10 mm.
    np.testing.assert_allclose(violation, [[0, 0], [0.03, 0], [0, -0.02]], atol=1e-12)


def biased_zmp(bias: np.ndarray):
    """A linear 'whole body': its ZMP is the reference's LIPM ZMP plus a fixed bias."""

    def zmp_of(reference: WalkReference) -> np.ndarray:
        t = reference.t_start + DT * np.arange(len(bias))
        return np.array([reference.zmp(float(s)) for s in t]) + bias

    return zmp_of


def test_filter_brings_a_biased_zmp_back_inside() -> None:
    toy = StandingToy()
    t = np.arange(0.0, 2.0 + DT / 2, DT)
    # The whole body's ZMP swings 70 mm forward for 0.4 s: 20 mm past the 50 mm edge.
    bias = np.stack([0.07 * bump(t, 1.0, 0.2), np.zeros_like(t)], axis=1)
    zmp_of = biased_zmp(bias)
    polygon = toy.phases[0].polygon
    assert polygon.margins(zmp_of(toy)).min() == pytest.approx(-0.02, abs=1e-9)
    for settings in (DynamicsFilterSettings(), DynamicsFilterSettings(gain=1.0, iterations=3)):
        result = dynamics_filter(toy, zmp_of, DT, settings=settings, verify=True)
        assert isinstance(result.reference, CorrectedWalkReference)
        assert result.max_violation[0] == pytest.approx(0.025, abs=1e-9)
        assert result.max_violation[-1] < 1e-3
        corrected = zmp_of(result.reference)
        assert polygon.margins(corrected).min() > settings.margin - 1e-3
        # The corrected reference is still a LIPM trajectory: zmp = c - c'' / omega^2.
        for s in (0.8, 1.0, 1.3):
            sample = result.reference.sample(s)
            np.testing.assert_allclose(
                sample.p_world_zmp,
                sample.p_world_com[:2] - sample.a_world_com[:2] / OMEGA**2,
                atol=1e-12,
            )


def test_filter_leaves_a_feasible_reference_alone() -> None:
    toy = StandingToy()
    n = int(round(2.0 / DT)) + 1
    result = dynamics_filter(toy, biased_zmp(np.zeros((n, 2))), DT)
    assert result.reference is toy
    assert result.max_violation == (0.0,)


def test_planner_filter_pass_restores_the_robot_and_plans_the_same(small_start) -> None:
    _, gait, placo_robot = small_start
    q0 = np.array(placo_robot.state.q)
    side = placo_robot.support_side.name
    plain = PlacoWalkPlanner(placo_robot, gait, dynamics_filter=None).plan(2, 0.06)
    filtered = PlacoWalkPlanner(
        placo_robot, gait, whole_body_pass=whole_body_pass(placo_robot)
    ).plan(2, 0.06)
    np.testing.assert_array_equal(np.array(placo_robot.state.q), q0)
    assert placo_robot.support_side.name == side
    # The small humanoid's short steps keep its whole-body ZMP inside: no correction.
    assert filtered.filter_result is not None
    assert filtered.filter_result.max_violation == (0.0,)
    for s in np.linspace(0.0, plain.t_end, 7):
        np.testing.assert_array_equal(filtered.com(s), plain.com(s))


def test_filter_leaves_the_plan_alone_when_the_pass_is_unusable() -> None:
    toy = StandingToy()
    n = int(round(2.0 / DT)) + 1
    diverged = np.zeros((n, 2))
    diverged[1200:] = np.nan
    result = dynamics_filter(toy, biased_zmp(diverged), DT)
    assert result.reference is toy
    assert "unusable at 801 samples" in result.note and "t=1.200 s" in result.note
    too_deep = np.zeros((n, 2))
    too_deep[900:1100, 0] = 0.2  # 150 mm past the edge, 155 mm past the shrunk one
    result = dynamics_filter(toy, biased_zmp(too_deep), DT)
    assert result.reference is toy
    assert "200 deeper than 50 mm" in result.note


def test_filter_corrects_around_a_few_unusable_samples() -> None:
    toy = StandingToy()
    t = np.arange(0.0, 2.0 + DT / 2, DT)
    bias = np.stack([0.07 * bump(t, 1.0, 0.2), np.zeros_like(t)], axis=1)
    bias[300] = np.nan  # a touchdown's impact: no ZMP
    bias[1500, 0] = 0.5  # a solver's kink
    result = dynamics_filter(toy, biased_zmp(bias), DT)
    assert isinstance(result.reference, CorrectedWalkReference)
    assert result.note == ""
    corrected = biased_zmp(bias)(result.reference)
    margins = toy.phases[0].polygon.margins(corrected)
    keep = np.ones(len(t), bool)
    keep[[300, 1500]] = False
    assert margins[keep].min() > 0.0


SCREEN_DT = 0.02


def constant_screen(p: tuple[float, float]):
    """A coarse pass whose multibody ZMP stands at ``p``."""
    n = int(round(2.0 / SCREEN_DT)) + 1
    return lambda reference: np.tile(np.array(p, dtype=float), (n, 1))


def no_fine_pass(reference: WalkReference) -> np.ndarray:
    raise AssertionError("the pass at pass_dt ran")


def test_screen_inside_by_margin_and_tolerance_skips_the_fine_pass() -> None:
    toy = StandingToy()  # hull: x in [-0.05, 0.05], y in [-0.08, 0.08]
    settings = DynamicsFilterSettings(margin=0.005, screen_dt=SCREEN_DT, screen_tolerance=0.01)
    result = dynamics_filter(
        toy, no_fine_pass, DT, settings=settings, screen=constant_screen((0.03, 0.0))
    )
    assert result.screened and result.reference is toy
    assert result.max_violation == (0.0,)
    assert result.screen_margin == pytest.approx(0.02, abs=1e-12)
    # without a screen period the screen is not run: the fine pass decides
    n = int(round(2.0 / DT)) + 1
    unscreened = DynamicsFilterSettings(screen_dt=None)
    result = dynamics_filter(
        toy, biased_zmp(np.zeros((n, 2))), DT, settings=unscreened, screen=no_fine_pass
    )
    assert not result.screened and result.screen_margin is None


def test_screen_near_an_edge_leaves_the_decision_to_the_fine_pass() -> None:
    toy = StandingToy()
    settings = DynamicsFilterSettings(margin=0.005, screen_dt=SCREEN_DT, screen_tolerance=0.01)
    t = np.arange(0.0, 2.0 + DT / 2, DT)
    bias = np.stack([0.07 * bump(t, 1.0, 0.2), np.zeros_like(t)], axis=1)
    plain = dynamics_filter(toy, biased_zmp(bias), DT, settings=settings)
    assert isinstance(plain.reference, CorrectedWalkReference)
    # 12 mm from the edge (< 5 + 10 mm), or a sample without a ZMP: the fine pass
    # runs and corrects exactly as without a screen
    nan_screen = constant_screen((0.0, 0.0))
    for screen, margin in (
        (constant_screen((0.038, 0.0)), 0.012),
        (lambda r: np.where(np.arange(101)[:, None] == 50, np.nan, nan_screen(r)), -math.inf),
    ):
        result = dynamics_filter(toy, biased_zmp(bias), DT, settings=settings, screen=screen)
        assert not result.screened
        assert result.screen_margin == pytest.approx(margin, abs=1e-12)
        assert isinstance(result.reference, CorrectedWalkReference)
        np.testing.assert_array_equal(result.reference.correction.p, plain.reference.correction.p)
        assert result.max_violation == plain.max_violation
    with pytest.raises(ShapeError, match="screening"):
        dynamics_filter(toy, no_fine_pass, DT, settings=settings, screen=lambda r: np.zeros((7, 2)))
    with pytest.raises(InvalidParameterError, match="screen_dt"):
        DynamicsFilterSettings(screen_dt=0.0)


@pytest.mark.slow
def test_talos_default_walk_is_screened_and_the_fine_pass_agrees() -> None:
    """Talos' default ten steps: the 20 ms screen finds the whole-body ZMP more than
    margin + tolerance inside, so the 4 ms pass is skipped; run anyway, the 4 ms
    pass finds no violation of the 5 mm-shrunk polygons either (the skip hides none)."""
    from udewalk.experiments.walk import WalkConfig, prepare_walk

    prepared = prepare_walk(WalkConfig(robot="talos", steps=10))
    reference = prepared.reference
    result = reference.filter_result
    assert result is not None and result.screened
    assert result.screen_margin is not None and result.screen_margin >= 0.015
    planner = prepared.controller._planner
    assert planner is not None and planner.whole_body_pass is not None
    fine = dynamics_filter(
        reference,
        planner.whole_body_pass(0.004),
        0.004,
        settings=DynamicsFilterSettings(screen_dt=None),
    )
    assert fine.reference is reference and fine.max_violation == (0.0,) and not fine.screened
