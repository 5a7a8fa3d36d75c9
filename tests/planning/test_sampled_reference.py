"""A plan held as arrays reads back as the PlaCo plan it was made from."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from udewalk.planning.placo_planner import PlacoWalkPlanner, PlacoWalkReference
from udewalk.planning.sampled_reference import SampledWalkReference

DT = 0.001
FIELDS = ("p_world_com", "v_world_com", "a_world_com", "p_world_zmp")
POSES = ("T_world_left", "T_world_right", "R_world_trunk")


@pytest.fixture(scope="module")
def plans(small_start):
    _, gait, placo_robot = small_start
    plan = PlacoWalkPlanner(placo_robot, gait, dynamics_filter=None).plan(4, 0.05)
    assert isinstance(plan, PlacoWalkReference)
    return plan, SampledWalkReference(plan, DT)


def test_on_the_control_grid_it_is_the_plan(plans) -> None:
    """At every grid time (and a tick clock's rounding of one) the feet and the trunk
    are PlaCo's bit for bit, the CoM and its ZMP PlaCo's to rounding (the cubic of
    the generator's constant-jerk sample), the phase the same one."""
    plan, sampled = plans
    assert sampled.samples == int(np.floor(plan.t_end / DT + 1e-9)) + 2
    for k in range(0, sampled.samples, 7):
        t = k * DT
        a, b = plan.sample(t), sampled.sample(t + 3e-14)  # a summed clock's drift
        for name in POSES:
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
        for name in FIELDS:
            np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=1e-12)
        assert b.phase.t_start == a.phase.t_start and b.phase.stance == a.phase.stance


def test_between_grid_times_the_com_is_exact_and_the_feet_interpolated(plans) -> None:
    """Off the grid the CoM is still the generator's cubic (1e-12 m); the soles are
    interpolated linearly between grid times: within a fraction of the swing's
    motion over one control period (its speed is well under 1 m/s)."""
    plan, sampled = plans
    for t in np.linspace(0.0, plan.t_end, 97)[1:-1] + 0.37 * DT:
        a, b = plan.sample(float(t)), sampled.sample(float(t))
        np.testing.assert_allclose(b.p_world_com, a.p_world_com, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.a_world_com, a.a_world_com, rtol=0, atol=1e-9)
        np.testing.assert_allclose(b.T_world_left, a.T_world_left, rtol=0, atol=1.0 * DT)
        np.testing.assert_allclose(sampled.zmp(float(t)), plan.zmp(float(t)), atol=1e-12)
    # held at the ends, as the plan
    np.testing.assert_allclose(sampled.com(-1.0), plan.com(-1.0), atol=1e-12)
    np.testing.assert_allclose(
        sampled.com(plan.t_end + 1.0), plan.com(plan.t_end + 1.0), atol=1e-12
    )


def test_stored_in_a_file_it_pickles_and_maps_back_the_same(plans, tmp_path) -> None:
    """The feet and trunk array goes to a file, the pickle carries its name only,
    and the mapped copy samples bit for bit as the original; the file is gone
    once mapped."""
    _, sampled = plans
    copy = pickle.loads(pickle.dumps(sampled))
    copy.store_poses(tmp_path)
    data = pickle.dumps(copy)
    assert len(data) < 0.1 * sampled.samples * 41 * 8  # the array is not in it
    back = pickle.loads(data)
    back.load_poses()
    assert list(tmp_path.iterdir()) == []
    for t in (0.0, 0.4567, 1.0, sampled.t_end):
        a, b = sampled.sample(t), back.sample(t)
        for name in FIELDS + POSES:
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name))


def test_another_reference_is_held_sample_by_sample(plans) -> None:
    """A reference that is not PlaCo's own (here the plan seen through
    ResumedWalkReference; a dynamics filter's CorrectedWalkReference likewise) is
    held as its samples every dt, CoM included: on the grid they are its samples
    bit for bit, between grid times interpolated (the CoM within its change over
    a period's fraction)."""
    from udewalk.planning.recovery_reference import ResumedWalkReference

    plan, _ = plans
    other = ResumedWalkReference(plan, 0.0)
    sampled = SampledWalkReference(other, DT)
    for k in range(0, sampled.samples, 13):
        a, b = other.sample(k * DT), sampled.sample(k * DT)
        for name in FIELDS + POSES:
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
    t = 0.5 * plan.t_end + 0.5 * DT
    np.testing.assert_allclose(sampled.com(t), plan.com(t), rtol=0, atol=1e-6)
