"""After a recovery the walk resumes: the rest of its footsteps from the landed feet."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.experiments.walk_tuning import default_tuning
from udewalk.planning.footsteps import Footstep
from udewalk.planning.recovery_reference import ResumedWalkReference
from udewalk.planning.steering import VelocityCommand
from udewalk.robots import load_robot
from udewalk.walking import WalkingConfig, WalkingController
from udewalk.walking.resume_planning import (
    InlineResumePlanner,
    PlacoRobotState,
    PlannerSetup,
    ProcessResumePlanner,
    ResumeRequest,
)


@pytest.fixture(scope="module")
def walk():
    robot = load_robot("small_humanoid")
    tuning = default_tuning(robot)
    config = WalkingConfig(
        mode="kinematic",
        steps=6,
        step_length=0.05,
        gait=tuning.gait,
        settling_time=tuning.settling_time,
        stepping=True,
    )
    return WalkingController(robot, config)


def _landed(controller, shift):
    """The interrupted instant (mid second single support), the replaced footstep and
    both feet as a recovery that moved that footstep by ``shift`` would leave them."""
    nominal = controller.reference
    singles = [p for p in nominal.phases if not p.is_double]
    t_int = 0.5 * (singles[1].t_start + singles[1].t_end)
    stance = singles[1].footsteps[0]
    after = nominal.phase_at(singles[1].t_end + 1e-6)
    replaced = next(f for f in after.footsteps if f.side != stance.side)
    T = np.array(replaced.T_world_sole)
    T[:2, 3] += shift
    feet = {stance.side: stance, replaced.side: Footstep(replaced.side, T)}
    return nominal, t_int, replaced, feet


def test_the_rest_of_the_walk_is_planned_from_the_landed_feet(walk) -> None:
    """The replaced footstep landed 3 cm out and 2 cm ahead: the remaining footsteps
    are the nominal ones moved 3 cm out, and ahead by 2 cm fading out linearly to
    none on the final pair, so the walk covers its planned distance;
    the plan starts at the given CoM and ends at rest over its last feet, and on
    the controller's clock it starts at the resume time."""
    offset = np.array([0.02, -0.03])
    nominal, t_int, replaced, feet = _landed(walk, offset)
    p_com = np.array(
        [
            *(0.5 * (feet["left"].p_world_sole[:2] + feet["right"].p_world_sole[:2])),
            nominal.com(0.0)[2],
        ]
    )
    plan = walk._resumed_plan(nominal, t_int, feet, p_com)
    assert plan is not None
    nominal_steps = nominal.footstep_plan.footsteps
    index = next(
        k
        for k, f in enumerate(nominal_steps)
        if k >= 2 and f.side == replaced.side and np.allclose(f.T_world_sole, replaced.T_world_sole)
    )
    rest = nominal_steps[index + 1 :]
    got = plan.footstep_plan.footsteps
    assert len(got) == 2 + len(rest)
    n = len(rest)
    for k, (mine, theirs) in enumerate(zip(got[2:], rest, strict=True)):
        assert mine.side == theirs.side
        weight = max(0.0, 1.0 - (k + 1) / (n - 1))
        np.testing.assert_allclose(
            mine.p_world_sole[:2],
            theirs.p_world_sole[:2] + [weight * offset[0], offset[1]],
            atol=1e-12,
        )
    np.testing.assert_allclose(plan.com(0.0)[:2], p_com[:2], atol=2e-3)
    end = plan.com(plan.t_end)[:2]
    last = 0.5 * (got[-1].p_world_sole[:2] + got[-2].p_world_sole[:2])
    np.testing.assert_allclose(end, last, atol=5e-3)
    # The forward offset fades out: the walk ends as far as the nominal one (its
    # distance), moved sideways by the lateral offset.
    np.testing.assert_allclose(end, nominal.com(nominal.t_end)[:2] + [0.0, -0.03], atol=5e-3)
    # Consecutive footsteps keep the nominal lateral spacing.
    spacing = [abs(got[k].p_world_sole[1] - got[k - 1].p_world_sole[1]) for k in range(3, len(got))]
    nominal_spacing = [
        abs(rest[k].p_world_sole[1] - rest[k - 1].p_world_sole[1]) for k in range(1, len(rest))
    ]
    np.testing.assert_allclose(spacing, nominal_spacing, atol=1e-12)
    resumed = ResumedWalkReference(plan, 7.0)
    assert resumed.t_start == pytest.approx(7.0)
    assert resumed.t_end == pytest.approx(7.0 + plan.t_end)
    s = resumed.sample(7.0 + 0.4)
    np.testing.assert_allclose(s.p_world_com, plan.sample(0.4).p_world_com)
    assert s.phase is resumed.phase_at(7.4) and s.t == pytest.approx(7.4)


def test_a_command_during_the_recovery_is_queued_and_walked_after(walk) -> None:
    """A command given while a recovery step's plan is followed is not refused: it
    is queued and the resumed walk follows it (its footsteps turn)."""
    nominal, t_int, _, feet = _landed(walk, np.zeros(2))
    sentinel = object.__new__(ResumedWalkReference)  # any plan but the nominal one
    walk._reference = sentinel
    try:
        assert walk.set_command(VelocityCommand(vx=0.05, yaw_rate=0.3), t_int) is None
        assert walk._queued_command is not None
        mid = 0.5 * (feet["left"].p_world_sole[:2] + feet["right"].p_world_sole[:2])
        plan = walk._resumed_plan(nominal, t_int, feet, np.array([*mid, nominal.com(0.0)[2]]))
        assert walk._queued_command is None
        yaw = [
            np.arctan2(f.T_world_sole[1, 0], f.T_world_sole[0, 0])
            for f in plan.footstep_plan.footsteps[2:]
        ]
        assert max(abs(y) for y in yaw) > 0.05  # the command's turn, not the straight plan
    finally:
        walk._reference = nominal
        walk._queued_command = None


@pytest.mark.slow
def test_a_walk_pushed_into_a_recovery_step_resumes_and_covers_its_distance(tmp_path) -> None:
    """Talos on the LIPM plant, 8 straight steps at 0.2 m/s, pushed 250 N sideways
    for 0.1 s mid-step (the fixture of tests/experiments/test_saved_run_steps.py
    without the turn): the step is adjusted, the walk resumes from the landed feet and
    ends as far along x as the plan (within 2 cm)."""
    import udewalk.experiments.walk as walk
    from udewalk.cli import main

    results = []
    original = walk.run_walk

    def run_walk(*args, **kwargs):
        results.append(original(*args, **kwargs))
        return results[-1]

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(walk, "run_walk", run_walk)
        status = main(
            [
                "walk", "--robot", "talos", "--vx", "0.2", "--steps", "8",
                "--single-support", "0.7", "--double-support", "0.3",
                "--push", "t=3.5,fy=250,duration=0.1", "--out", str(tmp_path / "run"),
                "--no-plots", "--no-replay",
            ]
        )  # fmt: skip
    assert status == 0
    (result,) = results
    stepping = result.summary["stepping"]
    assert stepping["steps_taken"] >= 1
    assert stepping["walk_resumed_at"]
    assert isinstance(result.followed, ResumedWalkReference)
    plan_end = result.reference.com(result.reference.t_end)
    final = np.asarray(result.data["com"])[-1]
    assert final[0] == pytest.approx(plan_end[0], abs=0.02)


def test_a_resumed_command_walk_keeps_each_steps_row() -> None:
    """A schedule of 0.13 m/s (row 0.13: 0.45 / 0.2 s steps, 12 mm apex) until 2.7 s,
    then 0.09 m/s (row 0.09: 0.47 / 0.235 s): steps 1-4 lift off fast (0.675, 1.325,
    1.975, 2.625 s), 5-6 slow. Resumed after a recovery in the second single support,
    the rest of the walk keeps each step's own row, as the nominal plan has it (it
    took the fastest command's row for every step)."""
    from udewalk.experiments.walk import WalkConfig, prepare_walk
    from udewalk.planning.steering import CommandSchedule

    schedule = CommandSchedule((0.0, 2.7), (VelocityCommand(vx=0.13), VelocityCommand(vx=0.09)))
    controller = prepare_walk(
        WalkConfig(robot="small_humanoid", steps=6, command=schedule)
    ).controller
    nominal, t_int, _, feet = _landed(controller, np.zeros(2))
    singles = [round(p.duration, 9) for p in nominal.phases if not p.is_double]
    assert singles == [0.45] * 4 + [0.47] * 2
    mid = 0.5 * (feet["left"].p_world_sole[:2] + feet["right"].p_world_sole[:2])
    plan = controller._resumed_plan(nominal, t_int, feet, np.array([*mid, nominal.com(0.0)[2]]))
    assert plan is not None
    resumed = [round(p.duration, 9) for p in plan.phases if not p.is_double]
    assert resumed == singles[-len(resumed) :] and 0.45 in resumed and 0.47 in resumed
    doubles = [round(p.duration, 9) for p in plan.phases[2:-1:2]]
    nominal_doubles = [round(p.duration, 9) for p in nominal.phases[2:-1:2]]
    assert doubles == nominal_doubles[-len(doubles) :]


def _request(controller, shift=(0.01, -0.02)):
    """The resume request of a recovery that moved the second step by ``shift``."""
    nominal, t_int, _, feet = _landed(controller, np.array(shift))
    footstep_plan, timing = controller._resume_request(nominal, t_int, feet)
    mid = 0.5 * (feet["left"].p_world_sole[:2] + feet["right"].p_world_sole[:2])
    return ResumeRequest(
        footstep_plan,
        np.array([*mid, nominal.com(0.0)[2]]),
        timing,
        PlacoRobotState.of(controller._planner.robot),
        controller.dt,
    )


def _inline(controller, request):
    """``request`` planned in the tick."""
    inline = InlineResumePlanner(controller._planner)
    inline.submit(request)
    return inline.result()


def _child(controller):
    """A child-process planner of ``controller``'s planner."""
    return ProcessResumePlanner(PlannerSetup.of(controller.robot.spec, controller._planner))


def _assert_same_plan(a, b) -> None:
    assert a.t_end == b.t_end and len(a.phases) == len(b.phases)
    for t in np.arange(0.0, a.t_end + 0.01, 0.0137):
        sa, sb = a.sample(float(t)), b.sample(float(t))
        for name in ("p_world_com", "v_world_com", "a_world_com", "T_world_left", "R_world_trunk"):
            np.testing.assert_array_equal(getattr(sa, name), getattr(sb, name))


def test_the_child_process_plans_the_resumed_walk_bit_for_bit_as_the_tick(walk) -> None:
    """The same request planned in the tick and in the child process (its own
    robot, put in the request's state) gives the same plan to the last bit, and the
    plan is the PlaCo plan the controller makes itself (CoM to 1e-12 m, feet exact
    on the grid); the child exits when closed and leaves no file."""
    import os

    request = _request(walk)
    here, child = _inline(walk, request), _child(walk)
    try:
        child.submit(request)
        process = child._process
        folder = child._folder
        there = child.result()
    finally:
        child.close()
    assert here.error is None and there.error is None, (here.error, there.error)
    _assert_same_plan(here.reference, there.reference)
    plan = walk._planner.plan_along(
        request.footstep_plan, p_world_com=request.p_world_com, timing=request.timing
    )
    for k in range(0, here.reference.samples - 1, 11):
        a, b = plan.sample(k * walk.dt), there.reference.sample(k * walk.dt)
        np.testing.assert_allclose(b.p_world_com, a.p_world_com, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(b.T_world_right, a.T_world_right)
    assert process.poll() is not None  # exited
    assert not os.path.exists(folder)


def test_a_failed_plan_or_a_dead_child_is_a_result_not_an_exception(walk) -> None:
    """Footsteps PlaCo cannot walk (two on one side) fail the same way in the tick and
    in the child: an error in the result; a child killed before it answers is one
    too ("exited", marked lost: the controller then makes the plan in the tick), and
    the next request starts a new child."""
    import dataclasses

    from udewalk.planning.footsteps import FootstepPlan

    good = _request(walk)
    steps = good.footstep_plan.footsteps
    bad = dataclasses.replace(
        good,
        footstep_plan=FootstepPlan(
            (steps[0], steps[0], *steps[2:]), good.footstep_plan.step_length
        ),
    )
    here, child = _inline(walk, bad), _child(walk)
    try:
        child.submit(bad)
        there = child.result()
        assert here.reference is None and there.reference is None
        assert here.error == there.error and "same side" in here.error
        child.submit(good)
        child._process.kill()
        dead = child.result()
        assert dead.reference is None and "exited" in dead.error
        assert dead.lost and not there.lost and not here.lost  # a lost child, not a bad plan
        child.submit(good)
        assert child.result().error is None
    finally:
        child.close()


def test_auto_plans_in_the_tick_inside_a_worker_process(walk, monkeypatch) -> None:
    """``resume_planning="auto"`` plans in a child process, except in a worker of
    multiprocessing (a daemonic Dask worker, a ProcessPoolExecutor's): there in the
    tick; a bad mode is refused."""
    import multiprocessing

    from udewalk.errors import InvalidParameterError

    assert walk.resume_planning == "auto"
    walk._resume_planner = None
    assert isinstance(walk._resumer(), ProcessResumePlanner)

    class Daemon:
        daemon = True

    for name, value in (("current_process", Daemon()), ("parent_process", object())):
        walk._resume_planner = None
        with monkeypatch.context() as patch:
            patch.setattr(multiprocessing, name, lambda value=value: value)
            try:
                assert isinstance(walk._resumer(), InlineResumePlanner), name
            finally:
                walk._resume_planner = None
    with pytest.raises(InvalidParameterError, match="resume_planning"):
        WalkingController(walk.robot, walk.config, resume_planning="thread")


#: Summary keys that differ between runs of one walk: wall and CPU times, tick-time
#: figures, the output files, and where a resume was planned (``stepping.resume``).
_RUN_KEYS = ("time", "_ms", "wall", "timing", "files", "cpu", "wait", "planning", "fallback")


def _timeless(x):
    """A summary without what differs between runs of one walk (:data:`_RUN_KEYS`)."""
    if isinstance(x, dict):
        return {k: _timeless(v) for k, v in x.items() if not any(s in k for s in _RUN_KEYS)}
    if isinstance(x, list):
        return [_timeless(v) for v in x]
    return x


@pytest.mark.slow
def test_a_mujoco_push_resumes_the_same_whether_planned_in_the_tick_or_the_child(
    monkeypatch,
) -> None:
    """Talos in MuJoCo, pushed 300 N at 270 deg for 0.1 s mid-step while walking: it
    steps, stands, and resumes its walk RESUME_LATENCY after it was found at rest;
    with the plan made in the tick or in the child process the run is the same to
    the last bit (every recorded array but the timings, the whole summary but its
    timings), the child's plan was ready in time and the child is gone. A child
    killed after the request changes nothing either: the switch tick plans inline."""
    from udewalk.experiments.push import PushSetup, run_push
    from udewalk.walking import walking_controller

    built = []
    original = walking_controller.WalkingController.__init__

    def init(self, *args, **kwargs):
        kwargs["resume_planning"] = mode
        original(self, *args, **kwargs)
        built.append(self)

    monkeypatch.setattr(walking_controller.WalkingController, "__init__", init)
    setup = PushSetup(
        robot="talos", force=300.0, direction_deg=270.0, phase="walking", stepping=True
    )
    runs = {}
    for mode in ("inline", "process"):
        result = run_push(setup, record=True)
        runs[mode] = (result.to_dict(), result.recording.arrays, built[-1])
    # A child that dies after the request: the plan is made in the switch tick instead.
    submit = ProcessResumePlanner.submit

    def submit_and_kill(self, request):
        submit(self, request)
        self._process.kill()

    monkeypatch.setattr(ProcessResumePlanner, "submit", submit_and_kill)
    mode = "process"
    lost = run_push(setup, record=True)
    assert built[-1].resume_log[0]["fallback"] is not None
    assert built[-1].resume_log[0]["planning"] == "inline" and built[-1].resume_failures == []
    assert _timeless(lost.to_dict()) == _timeless(runs["inline"][0])
    (inline, a, ci), (process, b, cp) = runs["inline"], runs["process"]
    assert inline["outcome"] == "recovered"
    log = cp.resume_log
    assert len(log) == 1 and log[0]["planning"] == "process" and not log[0]["failed"]
    assert log[0]["t_switch"] == pytest.approx(
        log[0]["t_request"] + walking_controller.RESUME_LATENCY, abs=1.5e-3
    )
    assert cp.resumed_at == ci.resumed_at == [log[0]["t_switch"]]
    assert _timeless(inline) == _timeless(process)
    for name in a:
        if "time" not in name:
            np.testing.assert_array_equal(np.asarray(b[name]), np.asarray(a[name]), err_msg=name)
    assert cp._resume_planner._process is None or cp._resume_planner._process.poll() is not None
