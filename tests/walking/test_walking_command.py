"""The walking controller steered by velocity commands: planned along the command, and
replanned mid-walk by ``set_command`` without a jump in the CoM or feet references."""

from __future__ import annotations

import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.experiments.walk_tuning import default_tuning
from udewalk.planning import VelocityCommand
from udewalk.robots import load_robot
from udewalk.walking import WalkingConfig, WalkingController


@pytest.fixture(scope="module")
def small():  # noqa: ANN201
    robot = load_robot("small_humanoid")
    return robot, default_tuning(robot).gait


def _yaw(T: np.ndarray) -> float:
    return math.atan2(T[1, 0], T[0, 0])


def test_a_command_walk_follows_the_command(small) -> None:
    robot, gait = small
    command = VelocityCommand(vx=0.05, yaw_rate=0.2)
    controller = WalkingController(
        robot, WalkingConfig(mode="kinematic", steps=6, command=command, gait=gait)
    )
    period = gait.single_support_duration + gait.double_support_duration
    footsteps = controller.reference.footstep_plan.footsteps
    for k in range(2, len(footsteps) - 1):  # each step turns by yaw_rate x period
        turn = _yaw(footsteps[k].T_world_sole) - _yaw(footsteps[k - 1].T_world_sole)
        assert turn == pytest.approx(0.2 * period)
    assert controller.warnings == ()
    assert controller.schedule().at(0.0) == command


def test_set_command_replans_without_a_jump(small) -> None:
    robot, gait = small
    controller = WalkingController(
        robot,
        WalkingConfig(mode="kinematic", steps=8, command=VelocityCommand(vx=0.05), gait=gait),
    )
    old = controller.reference
    t_replan = controller.set_command(VelocityCommand(vx=0.02, yaw_rate=0.3), t=1.2)
    assert t_replan is not None and t_replan > 1.2
    new = controller.reference
    assert new is not old
    phase = new.phase_at(t_replan)
    assert phase.is_double and phase.t_start == pytest.approx(t_replan)
    # identical before t_replan; continuous across it (positions, velocities)
    h = 1e-4
    for t in (0.3, 1.0, t_replan - 2 * h):
        a, b = old.sample(t), new.sample(t)
        np.testing.assert_allclose(a.p_world_com, b.p_world_com, atol=1e-12)
        np.testing.assert_allclose(a.T_world_left, b.T_world_left, atol=1e-12)
        np.testing.assert_allclose(a.T_world_right, b.T_world_right, atol=1e-12)
    before, after = new.sample(t_replan - h), new.sample(t_replan + h)
    assert np.linalg.norm(after.p_world_com - before.p_world_com) < 2 * h * 0.5  # < 0.5 m/s
    assert np.linalg.norm(after.v_world_com - before.v_world_com) < 2 * h * 5.0  # < 5 m/s^2
    for name in ("T_world_left", "T_world_right"):  # both feet stand still there
        np.testing.assert_allclose(getattr(after, name), getattr(before, name), atol=1e-6)
    # the steps after t_replan turn at the new rate
    period = gait.single_support_duration + gait.double_support_duration
    footsteps = new.footstep_plan.footsteps
    landed = [i for i, p in enumerate(new.phases) if p.t_start < t_replan and not p.is_double]
    first_new = len(landed) + 2  # footsteps[2 + k] is step k + 1's
    turn = _yaw(footsteps[first_new + 1].T_world_sole) - _yaw(footsteps[first_new].T_world_sole)
    assert turn == pytest.approx(0.3 * period)
    assert controller.schedule().at(t_replan) == VelocityCommand(vx=0.02, yaw_rate=0.3)
    # the walk still ends on time, feet side by side
    assert new.t_end == pytest.approx(old.t_end)
    with pytest.raises(InvalidParameterError, match="command"):
        controller.set_command((0.1, 0.0, 0.0))  # type: ignore[arg-type]
    assert controller.set_command(VelocityCommand(), t=new.t_end - 0.01) is None


def test_set_command_mid_run_keeps_tracking(small) -> None:
    """The kinematic walk through the run loop, the command changed from the loop at
    t = 1.5 s (forward, then a left turn): the walk completes, the CoM keeps tracking
    its reference to a fraction of a millimetre, and the later steps turn."""
    from udewalk.metrics.balance import BalanceCriteria
    from udewalk.plants.kinematic_plant import KinematicPlant
    from udewalk.runner import Scenario, run

    robot, gait = small
    controller = WalkingController(
        robot,
        WalkingConfig(mode="kinematic", steps=7, command=VelocityCommand(vx=0.05), gait=gait),
    )
    plant = KinematicPlant(robot, controller.initial_q, dt=controller.dt)
    t_end = controller.reference.t_end
    changed: list[float | None] = []

    def on_tick(t: float, q: object, truth: object) -> None:
        if not changed and t >= 1.5:
            changed.append(controller.set_command(VelocityCommand(yaw_rate=0.3), t=t))

    scenario = Scenario(duration=t_end, balance_from=t_end, criteria=BalanceCriteria())
    result = run(controller, plant, scenario, on_tick=on_tick)
    assert result.outcome == "recovered", result.failure
    (t_replan,) = changed
    assert t_replan is not None and t_replan > 1.5
    data = result.recorder.arrays()
    plan = data["t"] <= t_end
    error = np.linalg.norm(data["com"][plan, :2] - data["com_ref"][plan, :2], axis=1)
    assert error.max() < 5e-4
    footsteps = controller.reference.footstep_plan.footsteps
    assert _yaw(footsteps[-1].T_world_sole) > 0.3  # turned left after the change


def test_a_walk_that_starts_on_the_right_foot_completes() -> None:
    """Side steps to the right swing the right foot first, so the first stance is the
    left one, the side PlaCo's robot reports after the start pose, with its support frame
    still at the origin: the IK put the left sole there (0.085 m off on Talos) and
    diverged at the first lift-off."""
    from udewalk.experiments.walk import WalkConfig, run_walk

    result = run_walk(
        WalkConfig(
            robot="talos",
            steps=3,
            command=VelocityCommand(vy=-0.03),
            write_plots=False,
            write_replay=False,
        )
    )
    assert result.reference.footstep_plan.footsteps[2].side == "right"
    assert result.outcome == "completed", result.summary["failure"]
    assert result.summary["ik_com_error_max_m"] < 1e-4
