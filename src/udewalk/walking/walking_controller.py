"""The online walking controller: measured ``(q, v)`` in, :class:`JointCommand` out.

Each tick :meth:`WalkingController.step` reads only the measured state (the
robot model's conventions: base position and quaternion ``(x, y, z, w)``,
velocities in the base frame, joints in the model's order) and runs three
layers:

1. the reference: the footsteps and the CoM/ZMP plan of
   :mod:`udewalk.planning` (PlaCo), or a plan of zero steps (standing,
   :class:`~udewalk.walking.StandingReference`), sampled at ``t``;
   :meth:`WalkingController.replan` swaps it for another one;
2. the CoM loop: the SFC or UDE+SFC (:class:`~udewalk.control.ComController`)
   on the measured CoM, with the acceleration the whole-body layer actually
   produces fed back (anti-windup);
3. the whole-body layer: in ``"dynamics"`` mode the inverse dynamics
   (:class:`~udewalk.wholebody.id.InverseDynamicsController`) turns the CoM
   command, the soles and the trunk into joint torques; in ``"kinematic"``
   mode the CoM command (its ZMP saturated to the support polygon) is
   integrated over the tick on the LIPM and the inverse kinematics
   (:class:`~udewalk.wholebody.ik.WalkIk`) places the joints for it.

Usage, with any simulator or robot that gives ``(q, v)``::

    controller = WalkingController(robot, WalkingConfig(
        steps=4, step_length=0.1, gait=gait, settling_time=0.4))
    q, v = controller.initial_q, np.zeros(robot.nv)   # start the robot there
    controller.reset(q, v)
    while t < controller.reference.t_end:
        command = controller.step(t, q, v)            # command.tau, command.q ...
        q, v = my_simulator(command.tau)               # measured state
        t += controller.dt

:attr:`WalkingController.status` holds the tick's internals (d_hat, phase and
support, commanded and achieved CoM acceleration, QP status).
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from udewalk._records import unchecked
from udewalk._validation import finite_array
from udewalk.control import ComController
from udewalk.errors import InvalidParameterError, PlanningError, SolverError
from udewalk.model import LipmParameters
from udewalk.planning.base import ReferenceSample, WalkReference
from udewalk.planning.footsteps import Footstep, FootstepPlan
from udewalk.planning.placo_planner import PlacoWalkPlanner
from udewalk.planning.recovery_reference import RecoveryStepReference, ResumedWalkReference
from udewalk.planning.steering import (
    CommandFootsteps,
    CommandSchedule,
    StepLimits,
    VelocityCommand,
    WalkTiming,
    footsteps_from_command,
)
from udewalk.robots import Robot
from udewalk.walking.joint_command import JointCommand
from udewalk.walking.resume_planning import (
    InlineResumePlanner,
    PlacoRobotState,
    PlannerSetup,
    ProcessResumePlanner,
    ResumePlanner,
    ResumeRequest,
)
from udewalk.walking.standing_reference import StandingReference
from udewalk.walking.stepping import Stepping
from udewalk.walking.walking_config import WalkingConfig
from udewalk.walking.walking_status import WalkingStatus
from udewalk.walking.whole_body_pass import whole_body_pass
from udewalk.wholebody.base import WholeBodyTargets
from udewalk.wholebody.configuration_map import ConfigurationMap
from udewalk.wholebody.id import InverseDynamicsController, SoleRectangle, WholeBodyReference
from udewalk.wholebody.ik import WalkIk

#: After a recovery, how long both feet stay down before the walk resumes [s].
RESUME_DELAY = 0.5
#: ... with the capture point this close to the feet's midpoint [m] ...
RESUME_TOLERANCE = 0.03
#: ... and the CoM this slow [m/s].
RESUME_SPEED = 0.05
#: From the tick that finds the robot ready to resume to the tick that follows the
#: resumed plan [s] (simulated time; meanwhile the robot stands on the recovery's
#: plan, at rest): the plan is asked for then and made off the tick
#: (:mod:`udewalk.walking.resume_planning`). About 5 control periods of Talos'
#: resume plan's CPU time (60-70 ms here), loaded, run at the simulator's pace.
RESUME_LATENCY = 0.25
#: The resume planners a controller is built with (``resume_planning``).
RESUME_PLANNING = ("auto", "inline", "process")


@dataclasses.dataclass(eq=False)
class _PendingResume:
    """A resumed walk asked for at ``t_request``, followed from ``t_switch`` on, if
    the robot still stands on ``recovery`` then."""

    recovery: RecoveryStepReference
    t_request: float
    t_switch: float
    queued: VelocityCommand | None  # the command the plan took (given back if cancelled)
    asked: ResumeRequest
    request: ResumeRequest | None  # until sent, in the tick after the one that asks


class WalkingController:
    """Walks (or stands) a humanoid from its measured state, one tick at a time.

    Building a walking controller plans the walk: the IK brings PlaCo's robot
    to the start pose (soles side by side, CoM at the gait's height),
    :attr:`initial_q` is that pose, and the plan starts there at ``t = 0``. A
    standing controller (``config.steps == 0``) holds the pose that
    :meth:`reset` is given.

    Args:
        robot: The robot.
        config: Reference, CoM loop and whole-body settings.
        reference: A plan to follow instead of planning one (its start pose
            must be the robot's, e.g. a replanned walk).
        resume_planning: Where the walk resumed after a recovery is planned:
            ``"process"`` in a child process, off the tick (started at the first
            recovery step, stopped once the walk resumed), ``"inline"`` in the tick
            that asks for it; both give the same plan bit for bit
            (:mod:`udewalk.walking.resume_planning`). ``"auto"``: ``"process"``,
            except in a worker process of ``multiprocessing`` (a Dask worker of a
            sweep, a ``--find-max --jobs`` worker: runs measured by outcome, not by
            tick time, on cores the other workers use): ``"inline"``.

    Raises:
        InvalidParameterError: A step longer than the robot's limit.
        PlanningError: The planned ZMP leaves the support polygon.
        SolverError: The IK cannot reach the start pose.
    """

    def __init__(
        self,
        robot: Robot,
        config: WalkingConfig,
        *,
        reference: WalkReference | None = None,
        resume_planning: str = "auto",
    ) -> None:
        import placo

        if resume_planning not in RESUME_PLANNING:
            raise InvalidParameterError(
                "resume_planning", resume_planning, f"must be one of {RESUME_PLANNING}"
            )
        self.robot = robot
        self.config = config
        self.dt = config.dt
        placo_robot = robot.make_placo_robot()
        self.configuration_map = ConfigurationMap(robot.model, placo_robot.model)
        self._pin_data = robot.model.createData()
        self._ik: WalkIk | None = None
        self._reference: WalkReference | None = reference
        self._planner: PlacoWalkPlanner | None = None
        self._command_footsteps: CommandFootsteps | None = None
        self._schedule: CommandSchedule | None = None  # set_command's
        if config.walking:
            gait = config.gait
            assert gait is not None  # checked by WalkingConfig
            length = float(config.step_length or 0.0)
            if config.command is None and length > gait.max_step_length:
                raise InvalidParameterError(
                    "step_length",
                    length,
                    f"longer than {robot.name}'s step-length limit of {gait.max_step_length} m "
                    "(walking.max_step_length of its spec)",
                )
            placo.seed(0)  # reach_initial_pose adds random noise: runs repeat bit for bit
            self._ik = WalkIk(placo_robot, config.ik_settings())
            T_world_left = placo.flatten_on_floor(placo_robot.get_T_world_left())
            self._ik.reach_initial_pose(
                T_world_left, gait.feet_spacing, gait.com_height, gait.trunk_pitch
            )
            # PlaCo keeps the support frame it had at load (the origin) through the IK; a
            # walk whose first stance is that side (a right-first command walk) would have
            # the stance sole put back there, 0.085 m off on Talos, and the IK diverge.
            left = placo_robot.support_side.name == "left"
            T_support = placo_robot.get_T_world_left() if left else placo_robot.get_T_world_right()
            placo_robot.set_T_world_support(placo.flatten_on_floor(T_support))
            planner = PlacoWalkPlanner(
                placo_robot,
                gait,
                config.footstep_planner,
                check_dt=config.dt,
                whole_body_pass=whole_body_pass(placo_robot),
            )
            self._planner = planner
            if reference is None and config.command is not None:
                self._command_footsteps = self._footsteps(
                    CommandSchedule.of(config.command),
                    placo.flatten_on_floor(placo_robot.get_T_world_left()),
                    placo.flatten_on_floor(placo_robot.get_T_world_right()),
                )
                self._reference = planner.plan_along(
                    self._command_footsteps.plan, timing=self._command_footsteps.timing
                )
            elif reference is None:
                self._reference = planner.plan(config.steps, length)
            self.initial_q = self.configuration_map.q_from_placo(placo_robot.state.q)
            com_height = gait.com_height
        else:
            if config.mode == "kinematic":
                self._ik = WalkIk(placo_robot, config.ik_settings())
            self.initial_q = np.array(robot.q0, dtype=float)
            com_height = robot.com_height
        if config.com_height is not None:
            com_height = config.com_height
        self.params = LipmParameters(mass=robot.mass, com_height=com_height)
        self.com_controller = ComController.create(
            config.controller,
            self.params,
            settling_time=config.settling_time,
            damping_ratio=config.damping_ratio,
            filter_time_constant=config.filter_time_constant,
            dt=config.dt,
        )
        self._id: InverseDynamicsController | None = None
        if config.mode == "dynamics":
            self._id = self._make_inverse_dynamics()
        self._used = False  # a tick ran since the last reset
        self._nominal_reference = self._reference
        self._first_reference = self._reference
        self.stepping: Stepping | None = None
        if config.stepping:
            foot_height = config.gait.foot_height if config.gait is not None else 0.06 * com_height
            self.stepping = Stepping(
                robot, self.params.omega, config.dt, config.step_adjuster, foot_height
            )
        self._status: WalkingStatus | None = None
        self._failed: JointCommand | None = None
        # A walk a recovery step interrupted (its plan and when), a command given
        # meanwhile, and the times the walk resumed.
        self._interrupted: tuple[WalkReference, float] | None = None
        self._queued_command: VelocityCommand | None = None
        self.resumed_at: list[float] = []
        self.resume_failures: list[str] = []
        self.resume_log: list[dict[str, Any]] = []
        self._pending_resume: _PendingResume | None = None
        self._resume_planner: ResumePlanner | None = None
        self._resumer_prepared = False
        self._release_due = False
        #: Why resumes are planned in the tick though a child process was asked for
        #: (it could not be started), else None.
        self.resume_fallback: str | None = None
        self.resume_planning = resume_planning
        self._samples: list[tuple[float, WalkReference | None, ReferenceSample]] = []
        if self._planner is not None and self.stepping is not None:
            self._resumer()  # its set-up here, not in a tick (no process yet)

    def _footsteps(
        self,
        schedule: CommandSchedule,
        T_world_left: ArrayLike,
        T_world_right: ArrayLike,
        first_swing: str | None = None,
        steps: int | None = None,
    ) -> CommandFootsteps:
        gait = self.config.gait
        assert gait is not None
        return footsteps_from_command(
            schedule,
            T_world_left,
            T_world_right,
            steps=self.config.steps if steps is None else steps,
            step_period=gait.single_support_duration + gait.double_support_duration,
            first_lift_off=gait.startend_double_support_duration,
            feet_spacing=gait.feet_spacing,
            limits=StepLimits(
                gait.max_step_length,
                gait.max_lateral_step,
                gait.max_step_turn,
                max_speed=self.config.max_speed,
                clamp_speed=self.config.clamp_speed,
            ),
            first_swing=first_swing,  # type: ignore[arg-type]
            robot_name=self.robot.name,
            sole=(gait.foot_length, gait.foot_width),
            gaits=self.config.gaits,
        )

    def _make_inverse_dynamics(self) -> InverseDynamicsController:
        robot = self.robot
        sole = SoleRectangle.inside(robot.foot_length, robot.foot_width, robot.spec.foot.offset)
        return InverseDynamicsController(
            robot.make_placo_robot(),
            robot.model,
            self.com_controller,
            sole,
            self.initial_q,
            gains=self.config.whole_body_gains(),
            dt=self.config.dt,
            report_achieved=self.config.anti_windup,
        )

    # ----------------------------------------------------------------- access
    @property
    def reference(self) -> WalkReference:
        """The plan being followed (a standing one once :meth:`reset` ran)."""
        if self._reference is None:
            raise InvalidParameterError("reference", None, "call reset() first (standing)")
        return self._reference

    @property
    def nominal_reference(self) -> WalkReference:
        """The plan given or made before the run, or by :meth:`set_command`
        (:attr:`reference` until a recovery step replaces it; a walk resumed after
        a recovery, :attr:`resumed_at`, is followed as :attr:`reference` and does not
        replace this one)."""
        if self._first_reference is not None:
            return self._first_reference
        if self._nominal_reference is None:
            return self.reference
        return self._nominal_reference

    @property
    def status(self) -> WalkingStatus | None:
        """Internals of the last tick (None before the first)."""
        return self._status

    @property
    def inverse_dynamics(self) -> InverseDynamicsController | None:
        """The inverse-dynamics layer (dynamics mode), for its settings and diagnosis."""
        return self._id

    @property
    def inverse_kinematics(self) -> WalkIk | None:
        """The inverse-kinematics layer (kinematic mode)."""
        return self._ik

    def replan(self, reference: WalkReference) -> None:
        """Follow ``reference`` from the next tick on (same clock as :meth:`step`'s ``t``)."""
        self._reference = reference
        self._nominal_reference = reference
        self._first_reference = reference

    @property
    def command_footsteps(self) -> CommandFootsteps | None:
        """The footsteps of a velocity-command walk, with the commands and the
        clamping warnings (None for a walk of given step length)."""
        return self._command_footsteps

    @property
    def warnings(self) -> tuple[str, ...]:
        """Warnings of the plan (a velocity command clamped to the step limits)."""
        return () if self._command_footsteps is None else self._command_footsteps.warnings

    def schedule(self) -> CommandSchedule:
        """The commands the plan follows (a walk of given step length: its forward
        velocity, step length over step period)."""
        config, gait = self.config, self.config.gait
        if self._schedule is not None:
            return self._schedule
        if isinstance(config.command, CommandSchedule):
            return config.command
        assert gait is not None
        period = gait.single_support_duration + gait.double_support_duration
        return CommandSchedule.constant(VelocityCommand(vx=float(config.step_length or 0) / period))

    def set_command(self, command: VelocityCommand, t: float | None = None) -> float | None:
        """Walk with ``command`` from the next step boundary on, replanning the rest.

        The steps that lift off before the next double support (the one in the
        air included) keep their footsteps; from that double support's start
        ``t_r``, where both feet are on the ground, PlaCo's generator replans
        from the plan's CoM position, velocity and acceleration at ``t_r`` (no
        jump in the CoM or the feet references), along footsteps derived from
        ``command`` (clamped to the step limits, reported in :attr:`warnings`).
        The number of steps stays; with ``config.gaits`` the steps from ``t_r`` on
        walk the new command's row (the CoM height stays the walk's).

        Args:
            command: The new command.
            t: Current time [s] (default: the last tick's).

        Returns:
            ``t_r``, or None when no step is left to steer (the walk is ending).

        During a reactive recovery (:attr:`stepping`) the command is queued: the
        walk resumes with it from the landed feet (None is returned then).

        Raises:
            InvalidParameterError: A standing controller, not a command, or a walk
                resumed after a recovery.
            PlanningError: The replanned ZMP leaves the support polygon.
        """
        if not isinstance(command, VelocityCommand):
            raise InvalidParameterError("command", command, "must be a VelocityCommand")
        if self._planner is None:
            raise InvalidParameterError("command", command, "a standing controller has no walk")
        if self._reference is not self._nominal_reference:
            # A recovery step's plan: the command waits for the walk to resume.
            self._queued_command = command
            return None
        if isinstance(self._nominal_reference, ResumedWalkReference):
            raise InvalidParameterError(
                "command", command, "a walk resumed after a recovery is not steered (yet)"
            )
        now = t if t is not None else (self._status.t if self._status is not None else 0.0)
        reference = self._nominal_reference
        assert reference is not None
        phases = reference.phases
        # the next double support between two steps (not the last one)
        starts = [p.t_start for p in phases[1:-2] if p.is_double and p.t_start > now + 1e-9]
        if not starts:
            return None
        t_replan = starts[0]
        old = self.schedule()
        times = [s for s in old.times if s < t_replan - 1e-9]
        commands = list(old.commands[: len(times)])
        schedule = CommandSchedule((*times, t_replan), (*commands, command))
        plan = reference.footstep_plan.footsteps
        by_side = {plan[0].side: plan[0], plan[1].side: plan[1]}
        footsteps = self._footsteps(
            schedule,
            by_side["left"].T_world_sole,
            by_side["right"].T_world_sole,
            first_swing=plan[0].side,
        )
        previous = self._command_footsteps.warnings if self._command_footsteps else ()
        new_reference = self._planner.replan_along(
            reference, footsteps.plan, t_replan, timing=footsteps.timing
        )
        warnings = previous + tuple(w for w in footsteps.warnings if w not in previous)
        self._command_footsteps = dataclasses.replace(footsteps, warnings=warnings)
        self._schedule = schedule
        self._samples = []
        self.replan(new_reference)
        return t_replan

    def _resume(self, t: float) -> None:
        """After a recovery, both feet down for ``RESUME_DELAY`` and the measured
        capture point within ``RESUME_TOLERANCE`` of the feet's midpoint (CoM speed
        below ``RESUME_SPEED``): the rest of the interrupted walk (the footsteps after
        the one the recovery replaced, moved by its landing's lateral offset, the
        forward one fading out to the final pair: :meth:`_resume_request`; or, after a
        :meth:`set_command` in the recovery, footsteps of that command) is asked for,
        planned from the landed feet and the recovery reference's CoM
        ``RESUME_LATENCY`` later, and followed from then on
        (:class:`~udewalk.planning.recovery_reference.ResumedWalkReference`); the
        robot stands on the recovery's plan meanwhile. A recovery step in between
        drops the request (asked again once the robot is at rest)."""
        reference, stepping, status = self._reference, self.stepping, self._status
        if not isinstance(reference, RecoveryStepReference) or stepping is None or status is None:
            return
        pending = self._pending_resume
        if pending is not None:
            if pending.recovery is reference:
                resumer = self._resumer()
                if pending.request is not None:  # its own tick: the request's pickling
                    try:
                        resumer.submit(pending.request)
                    except OSError as exc:  # no child process here: the same plan inline
                        resumer = self._fall_back_inline(f"{exc!r}")
                        resumer.submit(pending.request)
                    pending.request = None
                if t >= pending.t_switch - 1e-9:
                    self._switch(t, pending)
                else:
                    resumer.advance()
                return
            self._cancel_resume()
        resumer = self._resumer()
        if not self._resumer_prepared:
            try:
                resumer.prepare()  # a child process starts planning's set-up now
            except OSError as exc:  # no child process here: the same plans inline
                self._fall_back_inline(f"{exc!r}")
            self._resumer_prepared = True
        phase = reference.phase_at(t)
        if phase is not reference.phases[-1] or t - phase.t_start < RESUME_DELAY:
            return
        if stepping.pending:
            return
        c, v = status.p_world_com[:2], status.v_world_com[:2]
        feet = {f.side: f for f in phase.footsteps}
        g = 0.5 * (feet["left"].p_world_sole[:2] + feet["right"].p_world_sole[:2])
        xi = c + v / self.params.omega
        if np.linalg.norm(xi - g) > RESUME_TOLERANCE or np.linalg.norm(v) > RESUME_SPEED:
            return
        assert self._interrupted is not None
        nominal, t_interrupted = self._interrupted
        queued = self._queued_command
        t_switch = t + RESUME_LATENCY
        try:
            request = self._resume_request(nominal, t_interrupted, feet)
        except (PlanningError, InvalidParameterError) as exc:
            request = None
            self.resume_failures.append(f"t={t:.3f}: {exc}")
        if request is None:  # the walk stays standing where the recovery left it
            self._interrupted = None
            self._release_resumer()
            return
        footstep_plan, timing = request
        assert self._planner is not None
        asked = ResumeRequest(
            footstep_plan,
            np.array(reference.com(t_switch), dtype=float),
            timing,
            PlacoRobotState.of(self._planner.robot),
            self.dt,
        )
        self._pending_resume = _PendingResume(reference, t, t_switch, queued, asked, asked)

    def _resumer(self) -> ResumePlanner:
        """The resume planner (made on first use, of :attr:`resume_planning`)."""
        if self._resume_planner is None:
            assert self._planner is not None
            mode = self.resume_planning
            if mode == "auto":
                worker = (
                    multiprocessing.current_process().daemon
                    or multiprocessing.parent_process() is not None
                )
                mode = "inline" if worker else "process"
            self._resume_planner = (
                ProcessResumePlanner(PlannerSetup.of(self.robot.spec, self._planner))
                if mode == "process"
                else InlineResumePlanner(self._planner)
            )
            self._resumer_prepared = False
        return self._resume_planner

    def _switch(self, t: float, pending: _PendingResume) -> None:
        """Follow the resumed walk asked for by ``pending`` from ``t`` on (waiting for
        its plan if it is not there yet), or record why there is none."""
        resumer = self._resume_planner
        assert resumer is not None and self.stepping is not None
        result = resumer.result()
        wait = resumer.wait
        fallback = None
        if result.lost:  # the child died: the same plan made here (the run as inline)
            fallback = result.error
            assert self._planner is not None
            inline = InlineResumePlanner(self._planner)
            inline.submit(pending.asked)
            result = inline.result()
        self._release_due = True  # in the next tick (closing its pipes and folder)
        self._pending_resume = None
        self._interrupted = None
        self.resume_log.append(
            {
                "t_request": pending.t_request,
                "t_switch": t,
                "planning": resumer.mode if fallback is None else "inline",
                "plan_cpu_s": result.cpu_time,
                "wait_s": wait,
                "failed": result.error is not None,
                "fallback": fallback,
            }
        )
        if result.reference is None:
            # The walk stays standing where the recovery left it (recorded).
            self.resume_failures.append(f"t={pending.t_request:.3f}: {result.error}")
            return
        self._reference = ResumedWalkReference(result.reference, t)
        self._nominal_reference = self._reference
        self._samples = []
        self.stepping.recovery_steps = 0
        self.stepping.resumed_at.append(t)
        self.resumed_at.append(t)

    def _fall_back_inline(self, reason: str) -> InlineResumePlanner:
        """Plan resumes in the tick from now on (a child process cannot be started
        here: ``reason``, kept in :attr:`resume_log`'s next entry)."""
        assert self._planner is not None
        if self._resume_planner is not None:
            self._resume_planner.close()
        inline = InlineResumePlanner(self._planner)
        self._resume_planner = inline
        self.resume_fallback = reason
        return inline

    def _release_resumer(self) -> None:
        """Let the resume planner's child process go (started again at the next
        recovery; it exits by itself, no wait)."""
        if self._resume_planner is not None and self._resumer_prepared:
            self._resume_planner.release()
            self._resumer_prepared = False

    def _cancel_resume(self) -> None:
        """Drop the resumed walk asked for (a recovery step came first)."""
        pending, self._pending_resume = self._pending_resume, None
        if self._resume_planner is not None:
            self._resume_planner.cancel()
        if pending is not None and pending.queued is not None and self._queued_command is None:
            self._queued_command = pending.queued

    def close(self) -> None:
        """Stop the resume planner's child process, if one runs (also done when the
        controller is garbage-collected, and at exit)."""
        if self._resume_planner is not None:
            self._resume_planner.close()
            self._resumer_prepared = False

    def _resumed_plan(
        self,
        nominal: WalkReference,
        t_interrupted: float,
        feet: dict[Any, Footstep],
        p_world_com: NDArray[np.float64],
    ) -> WalkReference | None:
        """The rest of ``nominal`` from the landed ``feet`` (None: nothing left),
        planned here (PlaCo's plan, not sampled)."""
        request = self._resume_request(nominal, t_interrupted, feet)
        if request is None:
            return None
        assert self._planner is not None
        footstep_plan, timing = request
        return self._planner.plan_along(footstep_plan, p_world_com=p_world_com, timing=timing)

    def _resume_request(
        self, nominal: WalkReference, t_interrupted: float, feet: dict[Any, Footstep]
    ) -> tuple[FootstepPlan, WalkTiming | None] | None:
        """The footsteps and timing of the rest of ``nominal`` from the landed
        ``feet`` (None: nothing left); takes the queued command."""
        plan = nominal.footstep_plan.footsteps
        phase = nominal.phase_at(t_interrupted)
        if phase.is_double:
            return None  # a push in a double support: the walk's next step is unchanged
        after = nominal.phase_at(phase.t_end + 1e-6)
        stance = phase.footsteps[0]
        replaced = [f for f in after.footsteps if f.side != stance.side]
        # The phases hold their own Footstep objects: the plan's is found by place.
        index = next(
            (
                k
                for k, f in enumerate(plan)
                if k >= 2
                and replaced
                and f.side == replaced[0].side
                and np.allclose(f.T_world_sole, replaced[0].T_world_sole, atol=1e-9)
            ),
            None,
        )
        if index is None or index + 1 >= len(plan):
            return None
        rest = plan[index + 1 :]
        # The last footstep brings the feet side by side: a walk of one step left
        # (that last one) ends standing where the recovery left it.
        if len(rest) < 2:
            return None
        if self._queued_command is not None:
            command, self._queued_command = self._queued_command, None
            commanded = self._footsteps(
                CommandSchedule.of(command),
                feet["left"].T_world_sole,
                feet["right"].T_world_sole,
                first_swing=rest[0].side,
                steps=len(rest),
            )
            return commanded.plan, commanded.timing
        # The landing's offset from the footstep it replaced: its forward part (in
        # that footstep's axes) fades out over the rest (weight 1 - (k + 1) / (n - 1)
        # on the k-th of n, none on the final pair), so the walk covers its planned
        # distance; its lateral part stays (fading it would narrow the stance of
        # consecutive steps and bring the legs together). If the fading asks a
        # stride beyond twice the step limit, the whole offset stays instead.
        R = np.asarray(plan[index].T_world_sole)[:2, :2]
        delta = feet[plan[index].side].p_world_sole[:2] - plan[index].p_world_sole[:2]
        forward = np.zeros(3)
        lateral = np.zeros(3)
        forward[:2] = R[:, 0] * float(R[:, 0] @ delta)
        lateral[:2] = R[:, 1] * float(R[:, 1] @ delta)
        n = len(rest)
        weights = [max(0.0, 1.0 - (k + 1) / (n - 1)) for k in range(n)]
        moved = self._moved(rest, forward, lateral, weights)
        limit = self.config.gait.max_step_length if self.config.gait is not None else np.inf
        other_side = "left" if rest[0].side == "right" else "right"
        chain = [feet[rest[0].side], feet[other_side], *moved]
        strides = [
            float(np.linalg.norm(chain[k].p_world_sole[:2] - chain[k - 2].p_world_sole[:2]))
            for k in range(2, len(chain))
        ]
        if max(strides) > 2.0 * limit + 1e-9:
            moved = self._moved(rest, forward, lateral, [1.0] * n)
        first = rest[0].side
        other = "left" if first == "right" else "right"
        initial = (feet[first], feet[other], *moved)
        return (
            FootstepPlan(initial, nominal.footstep_plan.step_length),
            self._rest_timing(index - 1),
        )

    def _rest_timing(self, first: int) -> WalkTiming | None:
        """A command walk's timing of its steps from ``first`` (from 0) on: each
        remaining step keeps its own row (its single support, the double support
        after it, its swing height), the resumed walk starting with the walk's first
        double support; None for a walk of one timing."""
        footsteps = self._command_footsteps
        timing = footsteps.timing if footsteps is not None else None
        if timing is None or not 0 <= first < timing.steps:
            return None
        return WalkTiming(
            (timing.support_durations[0], *timing.support_durations[2 * first + 1 :]),
            timing.swing_heights[first:],
            timing.rows[first:] if timing.rows else (),
        )

    @staticmethod
    def _moved(
        rest: Any, forward: NDArray[np.float64], lateral: NDArray[np.float64], weights: list[float]
    ) -> list[Footstep]:
        out = []
        for f, w in zip(rest, weights, strict=True):
            T = np.array(f.T_world_sole, dtype=float)
            T[:3, 3] += w * forward + lateral
            out.append(Footstep(f.side, T))
        return out

    # ----------------------------------------------------------------- loop
    def reset(self, q: ArrayLike, v: ArrayLike) -> None:
        """Start from the measured ``(q, v)``: CoM loop reset, standing plan made here.

        Args:
            q: Measured configuration, shape (nq,).
            v: Measured velocity, shape (nv,).
        """
        model = self.robot.model
        q = finite_array("q", q, (model.nq,))
        v = finite_array("v", v, (model.nv,))
        self.com_controller.reset()
        self._status = None
        self._failed = None
        if self._id is not None and self._used:
            # The QP holds each stance sole where it touched down: start a fresh one.
            self._id = self._make_inverse_dynamics()
        self._used = False
        self._interrupted = None
        if self._pending_resume is not None:
            self._cancel_resume()
        self._queued_command = None
        self.resumed_at = []
        self.resume_failures = []
        self.resume_log = []
        if self.stepping is not None:
            self.stepping.reset(q)
            if self._first_reference is not None:
                self._nominal_reference = self._first_reference
            self._reference = self._nominal_reference
        if not self.config.walking:
            pin.centerOfMass(model, self._pin_data, q)
            pin.updateFramePlacements(model, self._pin_data)
            foot = self.robot.spec.foot
            sole = SoleRectangle.inside(foot.length, foot.width, foot.offset)
            self._reference = StandingReference(
                self._pin_data.com[0],
                self._frame(model, "left_foot"),
                self._frame(model, "right_foot"),
                self._frame(model, "trunk")[:3, :3],
                sole.length,
                sole.width,
            )
            self._nominal_reference = self._reference
            self._first_reference = self._reference
        if self._ik is not None and not np.array_equal(q, self.initial_q):
            self._ik.robot.state.q = self.configuration_map.q_to_placo(q)
            self._ik.robot.update_kinematics()

    def _frame(self, model: pin.Model, name: str) -> NDArray[np.float64]:
        return np.asarray(self._pin_data.oMf[model.getFrameId(name)].homogeneous)

    def step(self, t: float, q: ArrayLike, v: ArrayLike) -> JointCommand:
        """One control tick from the measured state at time ``t`` [s].

        A failure of the whole-body layer (infeasible QP, diverged IK) does
        not raise: the command has ``ok`` False, its ``failure`` and
        ``message``, and every later tick returns it again.

        Args:
            t: Time since the start of the plan [s].
            q: Measured configuration, shape (nq,).
            v: Measured velocity, shape (nv,).
        """
        if self._failed is not None:
            return self._failed
        self._used = True
        if self._release_due:
            self._release_due = False
            self._release_resumer()
        if self.stepping is not None:
            d_hat = self._status.d_hat if self._status is not None else np.zeros(2)
            replanned = self.stepping.check(
                t,
                np.asarray(q, dtype=float),
                np.asarray(v, dtype=float),
                d_hat,
                self.reference,
                self._sample,
            )
            if replanned is not None:
                if (
                    self._interrupted is None
                    and self._planner is not None
                    and self._reference is self._nominal_reference
                ):
                    self._interrupted = (self.reference, t)
                self._reference = replanned
            elif self._interrupted is not None:
                self._resume(t)
        sample = self._sample(t)
        if self.stepping is not None and not isinstance(self._reference, RecoveryStepReference):
            # A sustained force (the estimate in the stepping's prediction): the plan's
            # CoM leans into it, so that the plan's ZMP holds it (Stepping.lean); a
            # recovery step's reference has its own shift.
            lean = self.stepping.lean()
            if lean is not None:
                shift, rate = lean
                sample = dataclasses.replace(
                    sample,
                    p_world_com=sample.p_world_com + np.array([shift[0], shift[1], 0.0]),
                    v_world_com=sample.v_world_com + np.array([rate[0], rate[1], 0.0]),
                )
        if self._id is not None:
            command = self._step_dynamics(t, q, v, sample)
        else:
            command = self._step_kinematic(t, q, v, sample)
        if not command.ok:
            self._failed = command
        return command

    def _sample(self, t: float) -> ReferenceSample:
        """The reference at ``t``; the last two samples are kept (a tick asks for ``t`` and
        ``t + dt``, the next tick for ``t + dt`` again)."""
        cache = self._samples
        if cache and abs(cache[-1][0] - t) < 1e-12 and cache[-1][1] is self._reference:
            return cache[-1][2]
        sample = self.reference.sample(t)
        self._samples = [(t, self._reference, sample)]
        return sample

    def _wholebody_reference(self, t: float, sample: ReferenceSample) -> WholeBodyReference:
        reference = self.reference
        t_next = min(t + self.dt, reference.t_end)
        h = t_next - t
        if h > 0:
            later = self._sample(t_next)
            v_left = (later.T_world_left[:3, 3] - sample.T_world_left[:3, 3]) / h
            v_right = (later.T_world_right[:3, 3] - sample.T_world_right[:3, 3]) / h
        else:
            v_left = v_right = np.zeros(3)
        # Built without WholeBodyReference's per-field validation (eight array
        # checks, ~0.1 ms a tick on Talos): every field comes from the plan's
        # samples, checked when the plan was made, or from their differences.
        reference_ = object.__new__(WholeBodyReference)
        for name, value in (
            ("p_world_com", sample.p_world_com),
            ("v_world_com", sample.v_world_com),
            ("a_world_com", sample.a_world_com),
            ("T_world_left_foot", sample.T_world_left),
            ("T_world_right_foot", sample.T_world_right),
            ("v_world_left_foot", v_left),
            ("v_world_right_foot", v_right),
            ("R_world_trunk", sample.R_world_trunk),
            ("support", sample.phase.stance),
        ):
            object.__setattr__(reference_, name, value)
        return reference_

    def _step_dynamics(
        self, t: float, q_in: ArrayLike, v_in: ArrayLike, sample: ReferenceSample
    ) -> JointCommand:
        id_ = self._id
        assert id_ is not None
        model = self.robot.model
        q = np.asarray(q_in, dtype=float)
        v = np.asarray(v_in, dtype=float)
        failure_message, group = "", None
        try:
            cmd = id_.step(q, v, self._wholebody_reference(t, sample))
            ok = cmd.success
            diagnosis = getattr(cmd, "failure", None)
        except SolverError as exc:  # a QP failure with its diagnosis
            ok, cmd, diagnosis = False, None, exc
        if diagnosis is not None:
            failure_message = str(diagnosis)
            group = getattr(diagnosis, "constraint_group", None)
        if cmd is None or not ok:
            if not failure_message:
                failure_message = "the inverse-dynamics QP failed"
            nan2 = np.full(2, np.nan)
            self._status = WalkingStatus(
                t=t,
                sample=sample,
                p_world_com=np.full(3, np.nan) if cmd is None else cmd.p_world_com,
                v_world_com=np.full(3, np.nan) if cmd is None else cmd.v_world_com,
                d_hat=nan2 if cmd is None else cmd.com.d_hat,
                zmp_commanded=nan2 if cmd is None else cmd.com.zmp,
                zmp_applied=nan2,
                a_commanded=nan2 if cmd is None else cmd.a_world_com_commanded[:2],
                a_achieved=nan2,
                clamped=False if cmd is None else cmd.clipped,
                qp_ok=False,
                wholebody_com_error=math.nan,
                wholebody_solve_time=math.nan if cmd is None else cmd.solve_time,
            )
            return JointCommand(
                ok=False,
                tau=np.zeros(model.nv - 6),
                q=q.copy(),
                v=np.zeros(model.nv),
                a=None,
                p_world_zmp=nan2,
                failure="qp_failed",
                message=failure_message,
                constraint_group=group,
            )
        omega2 = id_.lipm_omega2(cmd.p_world_com)
        zmp_applied = cmd.p_world_com[:2] - cmd.a_world_com_achieved[:2] / omega2
        v_next = v + cmd.qdd * self.dt
        # The per-tick records without their frozen __init__ (every field given).
        self._status = unchecked(
            WalkingStatus,
            t=t,
            sample=sample,
            p_world_com=cmd.p_world_com,
            v_world_com=cmd.v_world_com,
            d_hat=cmd.com.d_hat,
            zmp_commanded=cmd.com.zmp,
            zmp_applied=zmp_applied,
            a_commanded=cmd.a_world_com_commanded[:2],
            a_achieved=cmd.a_world_com_achieved[:2],
            clamped=cmd.clipped,
            qp_ok=True,
            wholebody_com_error=float(np.linalg.norm(cmd.p_world_com - sample.p_world_com)),
            wholebody_solve_time=cmd.solve_time,
        )
        return unchecked(
            JointCommand,
            ok=True,
            tau=cmd.tau,
            q=pin.integrate(model, q, v_next * self.dt),
            v=v_next,
            a=cmd.qdd,
            p_world_zmp=zmp_applied,
            failure=None,
            message="",
            constraint_group=None,
        )

    def _step_kinematic(
        self, t: float, q_in: ArrayLike, v_in: ArrayLike, sample: ReferenceSample
    ) -> JointCommand:
        ik = self._ik
        assert ik is not None
        model, data = self.robot.model, self._pin_data
        q = np.asarray(q_in, dtype=float)
        pin.centerOfMass(model, data, q, np.asarray(v_in, dtype=float))
        c, cd = data.com[0].copy(), data.vcom[0].copy()
        com = self.com_controller.step(
            c[:2], cd[:2], sample.p_world_com[:2], sample.v_world_com[:2], sample.a_world_com[:2]
        )
        polygon = sample.phase.polygon
        clamped = not polygon.contains(com.zmp, tolerance=0.0)
        zmp = polygon.clamp(com.zmp) if clamped else com.zmp
        # The LIPM over the tick with the ZMP held (the motion the IK is asked for).
        # Per axis in Python floats: the same operations in the same order as on the
        # (2,) arrays, so the same values bit for bit, without numpy's per-call cost.
        w, dt = self.params.omega, self.dt
        ch, sh = math.cosh(w * dt), math.sinh(w * dt)
        (zx, zy), (x, y), (vx, vy) = zmp.tolist(), c[:2].tolist(), cd[:2].tolist()
        x_next = zx + (x - zx) * ch + vx / w * sh
        y_next = zy + (y - zy) * ch + vy / w * sh
        a_applied = np.array(
            [
                ((x - zx) * w * sh + vx * ch - vx) / dt,
                ((y - zy) * w * sh + vy * ch - vy) / dt,
            ]
        )
        if self.config.anti_windup:
            self.com_controller.report_applied(a_applied)
        t_next = t + self.dt
        later = self._sample(min(t_next, self.reference.t_end))
        # Without WholeBodyTargets' checks: the plan's samples, checked when it was made.
        targets = unchecked(
            WholeBodyTargets,
            p_world_com=np.array([x_next, y_next, later.p_world_com[2]]),
            T_world_left=later.T_world_left,
            T_world_right=later.T_world_right,
            R_world_trunk=later.R_world_trunk,
            stance=later.phase.stance,
        )
        failure, message = None, ""
        try:
            solution: Any = ik.step(targets)
        except SolverError as exc:
            failure, message, solution = "qp_failed", str(exc), None
        if solution is not None and ik.diverged(solution):
            failure = "ik_diverged"
            message = (
                f"CoM error {solution.com_error:.4f} m, sole error {solution.foot_error:.4f} m "
                f"(threshold {ik.settings.divergence_threshold} m)"
            )
        self._status = unchecked(
            WalkingStatus,
            t=t,
            sample=sample,
            p_world_com=c,
            v_world_com=cd,
            d_hat=com.d_hat,
            zmp_commanded=com.zmp,
            zmp_applied=zmp,
            a_commanded=com.acceleration,
            a_achieved=a_applied,
            clamped=clamped,
            qp_ok=failure is None,
            wholebody_com_error=math.nan if solution is None else solution.com_error,
            wholebody_solve_time=math.nan if solution is None else solution.solve_time,
        )
        if failure is not None:
            return JointCommand(
                ok=False,
                tau=None,
                q=q.copy(),
                v=np.zeros(model.nv),
                a=None,
                p_world_zmp=zmp,
                failure=failure,
                message=message,
            )
        mapping = self.configuration_map
        return unchecked(
            JointCommand,
            ok=True,
            tau=None,
            q=mapping.q_from_placo(solution.q),
            v=mapping.v_from_placo(solution.dq),
            a=None,
            p_world_zmp=zmp,
            failure=None,
            message="",
            constraint_group=None,
        )
