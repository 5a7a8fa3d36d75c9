"""Tick times during recoveries, from constructed records."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.walking.stepping import recovery_tick_times, stepping_summary


def test_recovery_ticks_are_those_from_each_adjustment_to_after_its_touchdown() -> None:
    t = np.arange(0.0, 2.0, 1e-3)
    ctrl = np.full(t.shape, 0.2e-3)
    inside = (t >= 0.5) & (t <= 0.8 + 0.1)
    ctrl[inside] = 0.5e-3
    ctrl[np.argmax(t >= 0.6)] = 2e-3  # one slow tick in the recovery
    ctrl[np.argmax(t >= 1.5)] = 9e-3  # a slow tick outside it is not counted
    log = [{"t": 0.5, "t_touchdown": 0.8}]
    out = recovery_tick_times(t, ctrl, log, after=0.1)
    assert out["ticks"] == int(inside.sum())
    assert out["p50_ms"] == pytest.approx(0.5)
    assert out["max_ms"] == pytest.approx(2.0)
    assert out["over_1ms"] == 1
    # The other ticks of the run, for comparison: the slow one outside is there.
    assert out["outside"]["ticks"] == t.size - int(inside.sum())
    assert out["outside"]["p50_ms"] == pytest.approx(0.2)
    assert out["outside"]["max_ms"] == pytest.approx(9.0)
    assert out["outside"]["over_1ms"] == 1
    assert recovery_tick_times(t, ctrl, [], after=0.1)["ticks"] == 0


def test_a_resume_from_its_request_to_after_its_switch_is_a_recovery_window() -> None:
    """The tick that asks for the resumed walk's plan, the latency, the switch and
    ``after`` past it count; the standing between the recovery and the request does not."""
    t = np.arange(0.0, 3.0, 1e-3)
    ctrl = np.full(t.shape, 0.2e-3)
    ctrl[np.argmax(t >= 1.5)] = 9e-3  # the tick that asks for the plan
    log = [{"t": 0.5, "t_touchdown": 0.8}]
    out = recovery_tick_times(t, ctrl, log, after=0.1, resumes=[(1.5, 1.75)])
    step = (t >= 0.5) & (t <= 0.9)
    resume = (t >= 1.5 - 1e-9) & (t <= 1.85)
    assert out["ticks"] == int(step.sum() + resume.sum())
    assert out["max_ms"] == pytest.approx(9.0)
    assert out["outside"]["max_ms"] == pytest.approx(0.2)


def test_summary_without_stepping() -> None:
    assert stepping_summary(None, {}) == {"enabled": False, "steps_taken": 0, "steps": []}
