"""A push trial is a pure function of its setup, whatever ran before it in the process.

``push --find-max`` and ``udewalk sweep`` run many trials per worker process on
one cached :class:`~udewalk.robots.Robot` (``push_search._robot``). A trial run
after others in such a process must give bit for bit what the same trial gives
alone in a fresh process: every recorded figure, compared exactly (wall-clock
timings excepted).
"""

from __future__ import annotations

import concurrent.futures
import functools
import multiprocessing
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from udewalk.experiments.push import PushSetup, run_push
from udewalk.experiments.push_search import _robot, push_trial

ROBOT = "small_humanoid"
#: A lateral standing push; 300 N makes the small humanoid step and fall, 20 N
#: makes it step (its recovery-step path runs in both) with d_hat in the step
#: prediction (without it, the default, 20 N is held by the ankles).
SETUP = PushSetup(
    robot=ROBOT, controller="ude-sfc", direction_deg=90.0, duration=0.1, use_d_hat=True
)
FIRST_FORCE = 300.0
LATER_FORCE = 20.0

#: Summary keys measured on the wall clock (they differ from run to run).
_WALL_CLOCK_KEYS = (
    "timing",
    "solve_time_s",
    "check_ms",
    "recovery_tick_ms",
    "plan_cpu_s",
    "wait_s",
)


def _without_wall_clock(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _without_wall_clock(v) for k, v in value.items() if k not in _WALL_CLOCK_KEYS}
    if isinstance(value, list):
        return [_without_wall_clock(v) for v in value]
    return value


def _summary(result: Any) -> dict[str, Any]:
    summary: dict[str, Any] = _without_wall_clock(result.to_dict())
    return summary


@pytest.mark.slow
def test_a_trial_after_another_in_the_process_equals_it_alone() -> None:
    later = replace(SETUP, force=LATER_FORCE)
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=context) as pool:
        alone = pool.submit(functools.partial(run_push, later, record=True)).result()

    first = push_trial(SETUP, FIRST_FORCE)  # the grid's trial: fills the robot cache
    after = run_push(later, robot=_robot(ROBOT), record=True)

    assert first["outcome"] == "fell"  # the earlier trial took the falling path
    assert alone.stepping["steps_taken"] >= 1  # and this one a recovery step
    assert alone.trace is not None and after.trace is not None
    np.testing.assert_array_equal(after.trace.p_world_com, alone.trace.p_world_com)
    np.testing.assert_array_equal(after.trace.d_hat, alone.trace.d_hat)
    assert _summary(after) == _summary(alone)
