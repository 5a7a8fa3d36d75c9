"""Walking on the MuJoCo plant (inverse dynamics), with and without a push."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.experiments.push import PushSetup, run_push
from udewalk.experiments.walk import WalkConfig, run_walk
from udewalk.robots import load_robot


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


def test_small_humanoid_walks_on_mujoco():
    """Four steps in MuJoCo: the plan's distance is covered, the CoM tracks the plan."""
    result = run_walk(
        WalkConfig(
            robot="small_humanoid",
            steps=4,
            plant="mujoco",
            write_plots=False,
            write_replay=False,
        )
    )
    assert result.outcome == "completed", result.summary.get("failure")
    s = result.summary
    assert s["distance_m"] == pytest.approx(s["planned_distance_m"], rel=0.05)
    assert s["com_tracking_max_m"] < 5e-3
    data = result.data
    # The robot did stand on each foot alone (measured contact, the plant's ground truth).
    contact = data["feet_in_contact"]
    assert np.any(contact[:, 0] & ~contact[:, 1]) and np.any(contact[:, 1] & ~contact[:, 0])
    # ... for about the planned single-support time (4 steps), not more.
    planned = 4 * s["single_support_s"]
    assert s["single_support_measured_s"] == pytest.approx(planned, rel=0.15)
    # The MuJoCo CoM (recorded) moved forward by the plan's distance.
    assert data["com"][-1, 0] - data["com"][0, 0] == pytest.approx(s["planned_distance_m"], rel=0.1)


def test_lateral_push_while_walking_is_estimated(small):
    setup = PushSetup(
        robot="small_humanoid",
        phase="walking",
        steps=4,
        force=5.0,
        direction_deg=90.0,
        hold_time=1.5,
    )
    result = run_push(setup, robot=small, record=True)
    assert result.recovered, (result.outcome, result.failure)
    assert result.setup.start is not None and result.setup.start > 0.5  # mid single support
    np.testing.assert_allclose(result.force_estimate, result.push_force, atol=0.15 * 5.0)
    # The single-support bound is below the standing one (one sole, not two).
    assert result.bound.support == "single"
    assert result.bound.exact < 18.6
    # Balance is decided once the walk has ended: it cannot have settled before the
    # last step's end, so the time to settle counts from the push's end past it.
    push_end = result.setup.push_start + result.setup.duration
    walk_end = result.recording.reference.t_end
    assert result.balance["settled_at"] >= walk_end - 1e-9
    assert result.to_dict()["time_to_settle"] >= walk_end - push_end - 1e-9 > 0.0
    # ... and held for the push's hold time (not the walk's default 1 s)
    assert result.balance["t_decided"] - result.balance["settled_at"] == pytest.approx(
        1.5, abs=2e-3
    )
    # The walk's loop timing reaches the push result.
    assert result.timing.plant_ms > 0.0 and result.timing.controller_ms > 0.0


def test_a_walking_push_walks_with_the_gains_it_is_given(monkeypatch):
    """PushSetup.gains reach a walking push's inverse dynamics (they used to be dropped
    for the walk's defaults); None keeps the walking default, WALKING_GAINS."""
    import udewalk.experiments.walk as walk
    from udewalk.walking import WALKING_GAINS
    from udewalk.wholebody.id import InverseDynamicsGains

    used = []

    def prepare_only(config, *args, **kwargs):
        used.append(walk.prepare_walk(config).controller.config.whole_body_gains())
        raise RuntimeError("prepared")

    monkeypatch.setattr(walk, "run_walk", prepare_only)
    given = InverseDynamicsGains(joint_limits=False, torso_posture_kp=123.0)
    for gains in (given, None):
        setup = PushSetup(robot="small_humanoid", force=10.0, phase="walking", gains=gains)
        with pytest.raises(RuntimeError, match="prepared"):
            run_push(setup)
    assert used == [given, WALKING_GAINS]
    with pytest.raises(InvalidParameterError, match="gains"):
        WalkConfig(robot="small_humanoid", gains="stiff")
