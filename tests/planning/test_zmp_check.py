"""The dense ZMP check catches what a check at the generator's samples misses."""

import math

import numpy as np
import pytest

from udewalk.errors import PlanningError
from udewalk.planning import (
    Footstep,
    FootstepPlan,
    SupportPhase,
    SupportPolygon,
    WalkReference,
    check_zmp_in_support,
    require_zmp_in_support,
)

LENGTH, WIDTH = 0.2, 0.1
SAMPLE_DT = 0.05  # [s] period of the (pretend) generator's samples


def _T(x: float, y: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, 3] = [x, y]
    return T


LEFT = Footstep("left", _T(0.0, 0.1))
RIGHT = Footstep("right", _T(0.0, -0.1))
STEP = Footstep("left", _T(0.2, 0.1))


class ScriptedReference(WalkReference):
    """A reference whose ZMP is a given function: double [0, 1), right [1, 2), double [2, 3]."""

    def __init__(self, zmp) -> None:
        both = SupportPolygon.of_feet([LEFT.T_world_sole, RIGHT.T_world_sole], LENGTH, WIDTH)
        right = SupportPolygon.of_feet([RIGHT.T_world_sole], LENGTH, WIDTH)
        end = SupportPolygon.of_feet([RIGHT.T_world_sole, STEP.T_world_sole], LENGTH, WIDTH)
        phases = (
            SupportPhase(0.0, 1.0, "double", (LEFT, RIGHT), both),
            SupportPhase(1.0, 2.0, "right", (RIGHT,), right),
            SupportPhase(2.0, 3.0, "double", (RIGHT, STEP), end),
        )
        plan = FootstepPlan((LEFT, RIGHT, STEP, Footstep("right", _T(0.2, -0.1))), 0.2)
        super().__init__(
            phases, plan, omega=3.0, sample_dt=SAMPLE_DT, foot_length=LENGTH, foot_width=WIDTH
        )
        self._zmp = zmp

    def com(self, t):
        return np.array([*self._zmp(t), 0.9])

    def zmp(self, t):
        return np.asarray(self._zmp(t), dtype=float)

    def sample(self, t):  # pragma: no cover (not used by the check)
        raise NotImplementedError


def _right_sole_centre_with_bump(amplitude: float):
    """On the right sole's centre line; in single support a lateral bump that is
    zero at every multiple of SAMPLE_DT and peaks half-way between samples."""

    def zmp(t: float):
        y = -0.1
        if 1.0 <= t <= 2.0:
            y -= amplitude * math.sin(math.pi * t / SAMPLE_DT) ** 2
        return (0.0, y)

    return zmp


def test_bump_between_samples_passes_at_samples_and_fails_densely():
    amplitude = 0.08  # peaks 0.08 - WIDTH/2 = 30 mm outside the sole
    ref = ScriptedReference(_right_sole_centre_with_bump(amplitude))
    at_samples = [
        ref.phase_at(t).polygon.margin(ref.zmp(t)) for t in np.arange(0.0, 3.0, SAMPLE_DT)
    ]
    assert min(at_samples) >= 0.0  # a check at the generator's samples sees nothing
    check = check_zmp_in_support(ref, check_dt=1e-3)
    assert not check.ok
    # Dense sampling at 1 ms hits the peaks exactly (mid-points of 50 ms intervals).
    assert check.min_margin == pytest.approx(-(amplitude - WIDTH / 2), abs=1e-9)
    assert 1.0 < check.t_worst < 2.0
    assert check.p_worst[1] == pytest.approx(-0.1 - amplitude, abs=1e-9)
    # Outside while |sin| > sqrt(0.05/0.08): 2 * acos(sqrt(5/8)) / pi of each interval.
    fraction = 2 * math.acos(math.sqrt(WIDTH / 2 / amplitude)) / math.pi
    assert check.time_outside == pytest.approx(fraction * 1.0, abs=0.005)
    with pytest.raises(PlanningError, match=r"30\.00 mm outside"):
        require_zmp_in_support(ref)


def test_bump_inside_the_sole_passes():
    check = require_zmp_in_support(ScriptedReference(_right_sole_centre_with_bump(0.04)))
    assert check.ok
    assert check.min_margin == pytest.approx(WIDTH / 2 - 0.04, abs=1e-9)


def test_lift_off_instant_is_checked_against_the_stance_sole():
    """At t = 1 s the left foot lifts. The ZMP, crossing from between the feet
    into the right sole, is then 0.5 mm short of it (inside the double-support
    hull) and inside 1 ms later: only the lift-off instant itself is a violation."""

    def zmp(t: float):
        if t <= 1.0:
            y = -0.0495 * min(max((t - 0.5) / 0.5, 0.0), 1.0)
        else:
            y = max(-0.0495 - 0.505 * (t - 1.0), -0.1)
        return (0.0, y)

    ref = ScriptedReference(zmp)
    assert ref.phase_at(1.001).polygon.margin(ref.zmp(1.001)) > 0.0
    check = check_zmp_in_support(ref, check_dt=1e-3)
    assert not check.ok
    assert check.t_worst == pytest.approx(1.0, abs=1e-6)
    assert check.min_margin == pytest.approx(-0.0005, abs=1e-8)
    assert check.time_outside == pytest.approx(1e-3)  # one instant of a 1 ms grid
