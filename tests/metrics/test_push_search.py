"""Force-grid search: no monotonicity assumed, parallel trials, LIPM capture trial."""

from __future__ import annotations

import functools

import pytest

from udewalk.errors import InvalidParameterError
from udewalk.metrics import (
    LipmPushSetup,
    exact_push_bound,
    force_grid,
    grid_search,
    lipm_push_trial,
    recorded_trial,
)

NON_MONOTONIC = (
    (0.0, "recovered"),
    (10.0, "recovered"),
    (20.0, "recovered"),
    (30.0, "fell"),
    (40.0, "recovered"),
    (50.0, "not_settled"),
    (60.0, "recovered"),
)


def test_non_monotonic_table_reports_the_all_below_force_and_first_failure() -> None:
    trial = functools.partial(recorded_trial, NON_MONOTONIC)
    seen = []
    result = grid_search(trial, [f for f, _ in NON_MONOTONIC][::-1], jobs=2, on_trial=seen.append)
    assert result.max_recovered_all_below == 20.0
    assert result.first_failure is not None
    assert (result.first_failure.force, result.first_failure.outcome) == (30.0, "fell")
    assert result.recovered_above_first_failure == (40.0, 60.0)
    assert [(t.force, t.outcome) for t in result.trials] == list(NON_MONOTONIC)
    assert sorted(t.force for t in seen) == [f for f, _ in NON_MONOTONIC]
    assert result.jobs == 2
    as_dict = result.as_dict()
    assert as_dict["first_failure"] == {"force": 30.0, "outcome": "fell"}
    assert len(as_dict["trials"]) == len(NON_MONOTONIC)


def test_failing_smallest_force_and_a_raising_trial() -> None:
    table = ((0.0, "fell"), (10.0, "recovered"))
    result = grid_search(functools.partial(recorded_trial, table), [0.0, 10.0, 20.0], jobs=1)
    assert result.max_recovered_all_below is None
    assert result.first_failure is not None and result.first_failure.force == 0.0
    # 20 N is not in the table: the trial raises, recorded as "error".
    error = result.trials[-1]
    assert error.outcome == "error"
    assert "not in the recorded table" in error.metrics["error"]


def test_lipm_capture_trials_on_two_processes_find_the_exact_bound() -> None:
    setup = LipmPushSetup(mass=30.0, com_height=0.7, d_edge=0.08, duration=0.1)
    bound = exact_push_bound(30.0, 0.7, 0.08, 0.1)  # 381.6 N
    forces = force_grid(1.5 * bound, step=10.0)
    result = grid_search(functools.partial(lipm_push_trial, setup), forces, jobs=2)
    below = max(f for f in forces if f <= bound)
    assert result.max_recovered_all_below == below
    assert result.first_failure is not None
    assert result.first_failure.force == below + 10.0
    assert result.recovered_above_first_failure == ()
    # The pushed point above the CoM lowers the bound by z_c / h.
    high = LipmPushSetup(mass=30.0, com_height=0.7, d_edge=0.08, duration=0.1, push_height=0.9)
    f_high = exact_push_bound(30.0, 0.7, 0.08, 0.1, push_height=0.9)
    assert lipm_push_trial(high, 0.99 * f_high)["outcome"] == "recovered"
    assert lipm_push_trial(high, 1.01 * f_high)["outcome"] == "fell"


def test_force_grid_and_bad_input() -> None:
    assert force_grid(30.0) == (0.0, 10.0, 20.0, 30.0)
    assert force_grid(35.0, step=10.0, lower=5.0) == (5.0, 15.0, 25.0, 35.0)
    with pytest.raises(InvalidParameterError, match="forces"):
        grid_search(functools.partial(recorded_trial, ()), [], jobs=1)
    with pytest.raises(InvalidParameterError, match="jobs"):
        grid_search(functools.partial(recorded_trial, NON_MONOTONIC), [0.0], jobs=0)


@pytest.mark.slow
def test_find_max_push_grid_runs_mujoco_trials_on_two_processes() -> None:
    from udewalk.experiments.push import PushSetup
    from udewalk.experiments.push_search import find_max_push_grid

    setup = PushSetup(robot="small_humanoid", controller="ude-sfc", direction_deg=0.0)
    result = find_max_push_grid(setup, forces=[0.0, 60.0], jobs=2)
    # 60 N for 0.1 s is 3.3 times the exact bound (17.9 N): no ankle strategy holds it.
    assert result.bounds.exact == pytest.approx(17.9, abs=0.1)
    assert [t.outcome == "recovered" for t in result.search.trials] == [True, False]
    assert result.search.max_recovered_all_below == 0.0
    assert result.as_dict()["capture_point_bounds"]["support"] == "double"
