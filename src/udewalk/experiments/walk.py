"""Walk a humanoid: the walking controller on a plant, through the one run loop.

The pipeline of ``udewalk walk``, in four places:

1. build (:func:`prepare_walk`): the :class:`~udewalk.walking.WalkingController`
   plans the footsteps and the CoM/ZMP (PlaCo; the ZMP checked densely against
   the support polygons, :class:`~udewalk.errors.PlanningError` if it leaves
   them) and brings the robot to its start pose; the plant starts there;
2. run (:func:`udewalk.runner.run`): every tick the controller reads the
   plant's measured ``(q, v)`` and sends a joint command. On the ``lipm`` plant
   (:class:`~udewalk.plants.KinematicPlant`) the whole-body layer is the IK and
   the plant's CoM follows the pushed LIPM; on ``mujoco`` it is the inverse
   dynamics, whose torques MuJoCo integrates. After the last step the run goes
   on standing until the robot's balance is decided: a walk is ``completed``
   only if balance then holds (:mod:`udewalk.metrics.balance`);
3. measure (:func:`udewalk.metrics.walk_metrics.walk_summary`): every figure of
   the summary from the recorded arrays (on MuJoCo also the fall, torque-limit
   and friction-cone checks, the push-force estimation error and the timing);
4. write: ``summary.json`` (at the start, then with the results),
   ``trajectory.npz``, four plots (seven on MuJoCo: contact forces, CoPs and
   torques as well) and ``replay.html``; the trajectories and the summary are
   also written when the run is interrupted or the robot fails.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from udewalk._validation import (
    MAX_DT,
    MAX_RUN_DURATION,
    MAX_STEPS,
    at_most,
    count,
    finite,
    positive,
)
from udewalk.control import CONTROLLER_KINDS
from udewalk.errors import InvalidParameterError
from udewalk.experiments.saved_run import push_records
from udewalk.experiments.walk_plots import PLOT_FILES
from udewalk.experiments.walk_tuning import WalkTuning, default_tuning
from udewalk.io import RunFolder
from udewalk.metrics.balance import BalanceCriteria, balance_summary, foot_tracks
from udewalk.metrics.multibody_zmp import (
    ZMP_MULTIBODY_KEYS,
    contact_walk_zmp_metrics,
    kinematic_walk_zmp_metrics,
    sole_support_points,
)
from udewalk.metrics.walk_metrics import (
    RigidBodyLimits,
    SoleGeometry,
    walk_summary,
    walk_velocity,
)
from udewalk.planning.base import WalkReference
from udewalk.planning.steering import CommandSchedule, GaitTable, GaitTiming, VelocityCommand
from udewalk.plants.kinematic_plant import KinematicPlant
from udewalk.plants.mujoco_plant import MujocoPlant
from udewalk.plants.push import Push, PushSchedule
from udewalk.robots import Robot, list_specs, load_robot
from udewalk.robots.spec import GaitOverrides
from udewalk.runner import FEET, JointPlant, Progress, RunResult, Scenario, run
from udewalk.viewers.base import Viewer
from udewalk.walking import WalkingConfig, WalkingController
from udewalk.walking.stepping import default_adjuster_config, stepping_summary
from udewalk.wholebody.id import InverseDynamicsGains

#: The plants ``WalkConfig.plant`` accepts: the kinematic plant (IK, the CoM on
#: the pushed LIPM) and MuJoCo (inverse dynamics, torques).
WALK_PLANTS: tuple[str, ...] = ("lipm", "mujoco")

#: The files a walk writes into its folder (older ones a run does not rewrite are
#: removed when it starts: :class:`~udewalk.io.RunFolder`'s "remove-stale" policy).
WALK_OUTPUTS = ("summary.json", "trajectory.npz", *PLOT_FILES, "replay.html")

#: Gait overrides that make a walk's gait other than the one its spec's
#: ``[[walking.gait_by_speed]]`` rows were measured with (the fields a row sets, and
#: the CoM height): a command beyond the fastest row is then walked as asked, with
#: a warning, instead of clamped to that row's speed.
GAIT_TIMING_FIELDS = (
    "single_support_duration",
    "double_support_duration",
    "swing_height",
    "com_height",
)

#: Default step length as a fraction of the robot's step-length limit.
DEFAULT_STEP_FRACTION = 2.0 / 3.0


@dataclass(frozen=True)
class WalkConfig:
    """What to walk, how, and what to write.

    Attributes:
        robot: Name of a shipped robot (``udewalk robots`` lists them) or the
            path of a spec file (``.toml``).
        controller: ``"ude-sfc"`` or ``"sfc"``.
        steps: Number of steps (> 0).
        step_length: Forward offset between successive footsteps [m]; None
            takes two thirds of the robot's step-length limit (without a command).
        command: A velocity command (:class:`~udewalk.planning.steering.VelocityCommand`)
            or a schedule of them: the footsteps follow it within the robot's
            step limits (clamping is reported in the summary's ``warnings``), each
            step the gait timing of the spec's ``[[walking.gait_by_speed]]`` row of
            its own command (:func:`command_gaits`; the CoM height the row of the
            fastest command's), a faster command than the last row's clamped to
            that speed (only a warning, and one timing, when ``gait`` overrides
            one of :data:`GAIT_TIMING_FIELDS`); None walks straight steps of
            ``step_length``.
        pushes: Pushes on the robot (on the CoM for the LIPM plant).
        plant: ``"lipm"`` or ``"mujoco"``.
        dt: Control, plant and IK period [s].
        settling_time: Settling time of the CoM tracking error [s]; None takes
            the robot's default (:mod:`udewalk.experiments.walk_tuning`).
        damping_ratio: Damping ratio of the tracking error.
        filter_time_constant: UDE filter time constant [s]; None: 5 ms.
        footstep_planner: ``"repetitive"`` or ``"naive"``.
        gait: Gait parameters replacing the robot's (its spec's ``[walking]``
            table and :func:`~udewalk.experiments.walk_tuning.default_tuning`).
        whole_body: Check and replay the joint trajectories (off only for fast
            studies of the CoM loop; the loop runs the whole body anyway).
        write_plots: Write the PNG figures.
        write_replay: Write ``replay.html``.
        stepping: Reactive stepping (:mod:`udewalk.walking.stepping`).
        use_d_hat: The step adjuster predicts with the UDE estimate.
        balance: How balance is decided after the walk's end (hold time,
            horizon); None: the defaults (:class:`~udewalk.metrics.balance.BalanceCriteria`).
        gains: The inverse dynamics' gains (a MuJoCo walk); None:
            :data:`~udewalk.walking.WALKING_GAINS`.
    """

    robot: str
    controller: str = "ude-sfc"
    steps: int = 10
    step_length: float | None = None
    command: VelocityCommand | CommandSchedule | None = None
    pushes: tuple[Push, ...] = ()
    plant: str = "lipm"
    dt: float = 1e-3
    settling_time: float | None = None
    damping_ratio: float = 1.0
    filter_time_constant: float | None = None
    footstep_planner: str = "repetitive"
    gait: GaitOverrides = GaitOverrides()
    whole_body: bool = True
    write_plots: bool = True
    write_replay: bool = True
    stepping: bool = True
    use_d_hat: bool = False
    balance: BalanceCriteria | None = None
    gains: InverseDynamicsGains | None = None

    def __post_init__(self) -> None:
        if isinstance(self.robot, os.PathLike):
            object.__setattr__(self, "robot", os.fspath(self.robot))
        if not isinstance(self.robot, str) or not self.robot:
            raise InvalidParameterError("robot", self.robot, "must name a robot")
        if not isinstance(self.gait, GaitOverrides):
            raise InvalidParameterError("gait", self.gait, "must be a GaitOverrides")
        if self.balance is not None and not isinstance(self.balance, BalanceCriteria):
            raise InvalidParameterError("balance", self.balance, "must be a BalanceCriteria")
        if self.gains is not None and not isinstance(self.gains, InverseDynamicsGains):
            raise InvalidParameterError("gains", self.gains, "must be an InverseDynamicsGains")
        if self.controller not in CONTROLLER_KINDS:
            raise InvalidParameterError(
                "controller", self.controller, f"must be one of {list(CONTROLLER_KINDS)}"
            )
        steps = count("steps", self.steps, maximum=MAX_STEPS, why="bounds the plan and the logs")
        object.__setattr__(self, "steps", steps)
        if self.step_length is not None:
            length = finite("step_length", self.step_length)
            if length < 0.0:
                raise InvalidParameterError("step_length", self.step_length, "must be >= 0")
            object.__setattr__(self, "step_length", length)
        if self.command is not None:
            object.__setattr__(self, "command", CommandSchedule.of(self.command))
            if self.step_length is not None:
                raise InvalidParameterError(
                    "step_length",
                    self.step_length,
                    "give a step length or a velocity command, not both",
                )
        object.__setattr__(self, "pushes", PushSchedule.of(self.pushes).pushes)
        for i, push in enumerate(self.pushes):
            if not isinstance(push, Push):
                raise InvalidParameterError(f"pushes[{i}]", push, "must be a Push")
        if self.plant not in WALK_PLANTS:
            raise InvalidParameterError("plant", self.plant, f"must be one of {list(WALK_PLANTS)}")
        dt = at_most("dt", positive("dt", self.dt), MAX_DT, "the plan's phases need finer ticks")
        object.__setattr__(self, "dt", dt)
        if self.settling_time is not None:
            object.__setattr__(self, "settling_time", positive("settling_time", self.settling_time))
        object.__setattr__(self, "damping_ratio", positive("damping_ratio", self.damping_ratio))
        if self.filter_time_constant is not None:
            object.__setattr__(
                self,
                "filter_time_constant",
                positive("filter_time_constant", self.filter_time_constant),
            )


#: Progress of a running walk (for a progress line): ``t``, ``t_end``, ``wall``, ``fraction``.
WalkProgress = Progress


@dataclass(frozen=True, eq=False)
class WalkResult:
    """A finished (or failed, or interrupted) walk.

    Attributes:
        summary: The metrics, as written to ``summary.json``.
        data: The recorded arrays, as written to ``trajectory.npz``.
        reference: The planned walk.
        files: Files written, by role.
        followed: The reference followed at the end (``stepping.png`` draws its
            final support): a recovery step's when the walk stepped and stayed
            standing, the resumed walk (``ResumedWalkReference``) when it resumed
            its plan after the recovery, else the plan.
    """

    summary: dict[str, Any]
    data: dict[str, Any]
    reference: WalkReference
    files: dict[str, Path] = field(default_factory=dict)
    followed: WalkReference | None = None

    @property
    def outcome(self) -> str:
        """``"completed"``, ``"interrupted"`` or the failure (``"qp_failed"``, ...)."""
        return str(self.summary["outcome"])


@dataclass(frozen=True, eq=False)
class PreparedWalk:
    """Everything a walk needs, validated and built, before its loop runs.

    Attributes:
        config: The configuration.
        robot: The robot.
        tuning: Gait and gains used.
        step_length: Step length used [m].
        controller: The walking controller (its plan in ``controller.reference``).
        pushes: The pushes, as the plant applies them.
        gaits: The gait timing per speed a command walk's steps take
            (:func:`command_gaits`); None: one timing, ``tuning.gait``'s.
    """

    config: WalkConfig
    robot: Robot
    tuning: WalkTuning
    step_length: float
    controller: WalkingController
    pushes: PushSchedule
    gaits: GaitTable | None = None

    @property
    def reference(self) -> WalkReference:
        """The planned walk (the nominal one: recovery steps are in the controller's
        ``stepping`` log)."""
        return self.controller.nominal_reference

    def make_plant(self) -> JointPlant:
        """The plant of ``config.plant``, at the controller's start pose."""
        q0 = self.controller.initial_q
        if self.config.plant == "mujoco":
            return MujocoPlant(self.robot, self.pushes, q0=q0)
        return KinematicPlant(self.robot, q0, self.pushes, dt=self.config.dt)


def is_spec_path(name: str) -> bool:
    """Whether a ``robot`` value is a spec file's path (ends in ``.toml`` or has a folder)."""
    return name.endswith(".toml") or Path(name).name != name


def load_walk_robot(name: str) -> Robot:
    """The shipped robot ``name``, or the robot of the spec file at path ``name``.

    Raises:
        InvalidParameterError: ``name`` is neither a shipped robot nor a path
            (ends in ``.toml`` or has a folder), named ``robot``.
        RobotSpecError: The spec file is missing or bad.
    """
    known = list_specs()
    if name not in known and not is_spec_path(name):
        raise InvalidParameterError(
            "robot", name, f"unknown robot; known robots: {known} (or a .toml spec file's path)"
        )
    return load_robot(name)


def command_gaits(robot: Robot, overrides: GaitOverrides, com_height: float) -> GaitTable | None:
    """The timing of each of the spec's ``[[walking.gait_by_speed]]`` rows at the walk's
    CoM height ``com_height`` [m] (a row's own ``com_height`` is not used: the CoM
    height cannot change within a walk, PlaCo's generator plans one), each as
    :func:`~udewalk.experiments.walk_tuning.default_tuning` gives it with the
    walk's ``overrides``.

    Returns:
        The table; None when the spec has no rows or ``overrides`` sets one of
        :data:`GAIT_TIMING_FIELDS` (the walk then has one timing).
    """
    rows = robot.spec.gait.gait_by_speed
    if not rows or any(getattr(overrides, f, None) is not None for f in GAIT_TIMING_FIELDS):
        return None
    given = dataclasses.replace(overrides, com_height=com_height)
    timings = []
    for row in rows:
        gait = default_tuning(robot, given, speed=row.speed).gait
        timings.append(
            GaitTiming(
                gait.single_support_duration,
                gait.double_support_duration,
                gait.startend_double_support_duration,
                gait.foot_height,
            )
        )
    return GaitTable(tuple(row.speed for row in rows), tuple(timings))


def controller_stepping_summary(
    controller: WalkingController, data: dict[str, Any]
) -> dict[str, Any]:
    """The run's ``stepping`` block (:func:`~udewalk.walking.stepping.stepping_summary`)
    with the walk's resumes after a recovery: ``resume``, one entry per resume (when
    it was asked for and switched to, where it was planned, its CPU and wait times:
    timings, to drop from a same-summary comparison), and ``resume_failures``; the
    resumes' ticks are among ``recovery_tick_ms``'s."""
    resumes = [(r["t_request"], r["t_switch"]) for r in controller.resume_log]
    out = stepping_summary(controller.stepping, data, resumes)
    if out["enabled"]:
        out["resume"] = [dict(entry) for entry in controller.resume_log]
        out["resume_failures"] = list(controller.resume_failures)
    return out


def prepare_walk(config: WalkConfig) -> PreparedWalk:
    """Validate ``config`` against the robot, and build the plan, IK and controller.

    Raises:
        InvalidParameterError: Unknown robot, a step longer than the robot's
            limit, a push outside the walk's duration.
        PlanningError: The planned ZMP leaves the support polygon.
        SolverError: The IK cannot reach the initial pose.
    """
    robot = load_walk_robot(config.robot)
    schedule = None if config.command is None else CommandSchedule.of(config.command)
    speed = None if schedule is None else schedule.fastest_speed
    tuning = default_tuning(robot, config.gait, speed=speed)
    gait = tuning.gait
    if schedule is not None:
        step_length = 0.0  # the command's footsteps (clamped to the limits)
    elif config.step_length is None:
        step_length = round(DEFAULT_STEP_FRACTION * gait.max_step_length, 3)
    else:
        step_length = config.step_length
    if step_length > gait.max_step_length:
        raise InvalidParameterError(
            "step_length",
            step_length,
            f"longer than {robot.name}'s step-length limit of {gait.max_step_length} m "
            "(walking.max_step_length of its spec)",
        )
    gaits = None if schedule is None else command_gaits(robot, config.gait, gait.com_height)
    duration = gait.walk_duration(config.steps)
    if gaits is not None:  # at most the slowest row's (the plan's own is checked below)
        duration = max(duration, *(_walk_duration(t, config.steps) for t in gaits.timings))
    if not duration <= MAX_RUN_DURATION:  # the logs are preallocated per tick
        raise InvalidParameterError(
            "steps",
            config.steps,
            f"the walk would last {duration:g} s, more than {MAX_RUN_DURATION:g} s",
        )
    if gaits is None:
        PushSchedule.of(config.pushes).check_within(duration)
    tuning = WalkTuning(
        gait,
        tuning.settling_time if config.settling_time is None else config.settling_time,
        config.damping_ratio,
        tuning.filter_time_constant
        if config.filter_time_constant is None
        else config.filter_time_constant,
    )

    controller = WalkingController(
        robot,
        WalkingConfig(
            controller=config.controller,
            mode="dynamics" if config.plant == "mujoco" else "kinematic",
            steps=config.steps,
            step_length=None if schedule is not None else step_length,
            command=schedule,
            max_speed=max((r.speed for r in robot.spec.gait.gait_by_speed), default=None),
            clamp_speed=all(getattr(config.gait, f, None) is None for f in GAIT_TIMING_FIELDS),
            gaits=gaits,
            gait=gait,
            footstep_planner=config.footstep_planner,
            settling_time=tuning.settling_time,
            damping_ratio=tuning.damping_ratio,
            filter_time_constant=tuning.filter_time_constant,
            dt=config.dt,
            gains=config.gains,
            stepping=config.stepping,
            step_adjuster=default_adjuster_config(robot, use_d_hat=config.use_d_hat),
        ),
    )
    if controller.command_footsteps is not None:
        step_length = controller.command_footsteps.plan.step_length
    if gaits is not None:  # the plan's duration, its steps each at its own timing
        reference = controller.nominal_reference
        PushSchedule.of(config.pushes).check_within(reference.t_end - reference.t_start)
    return PreparedWalk(
        config, robot, tuning, step_length, controller, PushSchedule.of(config.pushes), gaits
    )


def _walk_duration(timing: GaitTiming, steps: int) -> float:
    """Duration [s] of a walk of ``steps`` steps all of ``timing``."""
    return (
        2.0 * timing.startend_double_support_duration
        + steps * timing.single_support_duration
        + max(steps - 1, 0) * timing.double_support_duration
    )


def gait_segments(prepared: PreparedWalk) -> list[dict[str, Any]] | None:
    """The runs of consecutive steps that walk one ``[[walking.gait_by_speed]]`` row
    (steps numbered from 1), each with its row's speed and timing; None for a walk
    of one timing."""
    footsteps = prepared.controller.command_footsteps
    timing = None if footsteps is None else footsteps.timing
    gaits = prepared.gaits
    if timing is None or gaits is None:
        return None
    out: list[dict[str, Any]] = []
    for k, row in enumerate(timing.rows):
        if out and out[-1]["row"] == row:
            out[-1]["last_step"] = k + 1
            continue
        gait = gaits.timings[row]
        out.append(
            {
                "first_step": k + 1,
                "last_step": k + 1,
                "row": row,
                "row_speed_m_s": gaits.speeds[row],
                "single_support_s": gait.single_support_duration,
                "double_support_s": gait.double_support_duration,
                "swing_height_m": gait.swing_height,
            }
        )
    return out


def run_walk(
    config: WalkConfig,
    out_dir: str | Path | None = None,
    *,
    progress: Callable[[WalkProgress], None] | None = None,
    viewer: Viewer | None = None,
) -> WalkResult:
    """Plan and run a walk, then write its summary, trajectories, plots and replay.

    A failure of the robot (QP failure, IK divergence) ends the run and becomes
    its ``outcome``; a ``KeyboardInterrupt`` writes what was recorded (outcome
    ``"interrupted"``) and is raised again.

    Args:
        config: What to run.
        out_dir: Output folder (None writes nothing).
        progress: Called about every 0.1 s of simulated time.
        viewer: Shown every tick's configuration (e.g. a live meshcat view).

    Raises:
        InvalidParameterError: Bad input (see :func:`prepare_walk`).
        PlanningError: The plan is not feasible.
    """
    folder = None if out_dir is None else RunFolder(out_dir, outputs=WALK_OUTPUTS)
    if folder is not None:
        folder.check()  # an unusable folder is bad input: refuse it before planning
    prepared = prepare_walk(config)
    summary = _summary_header(prepared)
    # summary.json first ("running") and last (a final outcome, whatever ends the run)
    with contextlib.nullcontext() if folder is None else folder.running(summary):
        return _run_prepared(prepared, summary, folder, progress=progress, viewer=viewer)


def _run_prepared(
    prepared: PreparedWalk,
    summary: dict[str, Any],
    folder: RunFolder | None,
    *,
    progress: Callable[[WalkProgress], None] | None,
    viewer: Viewer | None,
) -> WalkResult:
    reference = prepared.reference
    plant = prepared.make_plant()
    show_footsteps = getattr(viewer, "show_footsteps", None)
    if show_footsteps is not None:
        show_footsteps(
            list(reference.footstep_plan.T_world_soles),
            reference.foot_length,
            reference.foot_width,
            [f.side for f in reference.footstep_plan.footsteps],
        )
    on_tick = None
    if viewer is not None:
        status = prepared.controller

        def on_tick(t: float, q: Any, truth: Any) -> None:
            s = status.status
            viewer.show(
                t,
                q,
                p_world_com=truth.p_world_com,
                p_world_com_ref=None if s is None else s.sample.p_world_com,
            )

    scenario = Scenario(
        duration=reference.t_end - reference.t_start,
        balance_from=reference.t_end,
        criteria=prepared.config.balance
        if prepared.config.balance is not None
        else BalanceCriteria(),
        name="walk",
    )
    result = run(prepared.controller, plant, scenario, progress=progress, on_tick=on_tick)
    outcome = "completed" if result.outcome == "recovered" else result.outcome
    walk = _finish(prepared, plant, result, summary, outcome, folder)
    if result.outcome == "interrupted":
        raise KeyboardInterrupt
    return walk


def _summary_header(prepared: PreparedWalk) -> dict[str, Any]:
    config, tuning, robot = prepared.config, prepared.tuning, prepared.robot
    reference = prepared.reference
    gains = prepared.controller.com_controller.axes[0].gains
    check = getattr(reference, "zmp_check", None)
    return {
        "robot": robot.name,
        "controller": config.controller,
        "plant": config.plant,
        "steps": reference.footstep_plan.steps,
        "step_length_m": prepared.step_length,
        "pushes": push_records(config.pushes),
        "duration_s": reference.t_end - reference.t_start,
        "dt_s": config.dt,
        "mass_kg": robot.mass,
        "com_height_m": tuning.gait.com_height,
        "omega_rad_s": reference.omega,
        "settling_time_s": tuning.settling_time,
        "damping_ratio": tuning.damping_ratio,
        "filter_time_constant_s": tuning.filter_time_constant,
        "k1": gains.k1,
        "k2": gains.k2,
        "single_support_s": tuning.gait.single_support_duration,
        "double_support_s": tuning.gait.double_support_duration,
        "startend_double_support_s": tuning.gait.startend_double_support_duration,
        "feet_spacing_m": tuning.gait.feet_spacing,
        "swing_height_m": tuning.gait.foot_height,
        "trunk_pitch_rad": tuning.gait.trunk_pitch,
        "planned_distance_m": reference.footstep_plan.distance,
        "planned_zmp_min_margin_m": None if check is None else check.min_margin,
        "command": None if config.command is None else CommandSchedule.of(config.command).as_list(),
        "gait_segments": gait_segments(prepared),
        "warnings": list(prepared.controller.warnings),
    }


def _finish(
    prepared: PreparedWalk,
    plant: JointPlant,
    result: RunResult,
    header: dict[str, Any],
    outcome: str,
    folder: RunFolder | None,
) -> WalkResult:
    config, robot = prepared.config, prepared.robot
    reference = prepared.reference
    data: dict[str, Any] = result.recorder.arrays()
    failure = result.failure
    if outcome == "interrupted" and failure is None and folder is not None:
        # the signal that stopped the loop, and when ("SIGINT" / "SIGTERM")
        failure = folder.interruption(float(data["t"][-1]) if len(data["t"]) else None)
    left, right = ((r.length, r.width, r.offset) for r in robot.spec.foot.rectangles)
    rigid = None
    if isinstance(plant, MujocoPlant):
        rigid = RigidBodyLimits(
            tau_limit=np.asarray(plant.tau_limit),
            friction=float(plant.options.friction),
            sole=(SoleGeometry(*left), SoleGeometry(*right)),
        )
    summary = dict(header)
    summary["gait_segments"] = gait_segments(prepared)  # after any set_command
    summary["outcome"] = outcome
    summary["failure"] = failure
    summary.update(
        walk_summary(
            data,
            reference,
            dt=config.dt,
            mass=robot.mass,
            joint_names=robot.joint_names,
            position_lower=robot.position_lower,
            position_upper=robot.position_upper,
            velocity_limit=robot.velocity_limit,
            pushes=config.pushes,
            estimates_disturbance=config.controller != "sfc",
            loop_wall=result.wall,
            joints=config.whole_body,
            rigid_body=rigid,
        )
    )
    summary["balance"] = None if result.balance is None else result.balance.as_dict()
    n = len(data["t"])
    if n:
        summary.update(
            balance_summary(
                base_tilt=data["base_tilt"],
                p_world_com=data["com"],
                feet=foot_tracks(data["T_world_soles"], data["feet_in_contact"]),
                min_leg_distance=data["min_leg_distance"]
                if np.any(np.isfinite(data["min_leg_distance"]))
                else None,
            )
        )
    summary["stepping"] = controller_stepping_summary(prepared.controller, data)
    footsteps = prepared.controller.command_footsteps
    summary.update(
        walk_velocity(
            data["t"],
            data["T_world_soles"],
            reference,
            prepared.controller.schedule() if config.command is not None else None,
            None if footsteps is None else footsteps.headings,
        )
    )
    # The whole-body ZMP of the recorded motion: the IK's against the plan's supports (a
    # kinematic plant's walk), MuJoCo's against the soles it has in contact.
    if isinstance(plant, MujocoPlant):
        summary.update(
            contact_walk_zmp_metrics(
                robot.model,
                data["t"],
                data["q"],
                data["T_world_soles"],
                data["feet_in_contact"],
                sole_support_points(robot.spec.foot),
                config.dt,
            )
        )
    elif config.whole_body:
        summary.update(
            kinematic_walk_zmp_metrics(robot.model, data["t"], data["q"], reference, config.dt)
        )
    else:
        summary.update(dict.fromkeys(ZMP_MULTIBODY_KEYS))
    summary["fell"] = outcome == "fell"  # every plant's summary has the same keys
    summary["fall_time_s"] = failure["t"] if outcome == "fell" and failure else None
    if rigid is not None:  # the constants the checks and plots use
        data["tau_limit"] = rigid.tau_limit
        data["friction"] = np.array(rigid.friction)
        common = robot.spec.foot.common  # inside both feet; each foot's own per foot
        data["sole_bounds"] = SoleGeometry(common.length, common.width, common.offset).bounds()
        data["sole_bounds_per_foot"] = np.stack(
            [s.bounds() for s in (SoleGeometry(*left), SoleGeometry(*right))]
        )
        data["feet"] = np.array(FEET)
    if config.whole_body:  # [rad], (2, nu): lower, upper, in joint_names order
        data["joint_position_limits"] = np.stack(
            [robot.model.lowerPositionLimit[7:], robot.model.upperPositionLimit[7:]]
        )
        data["joint_names"] = np.array(robot.joint_names)
    if not config.whole_body:
        data["q"] = data["q"][:, :0]
    files: dict[str, Path] = {}
    if folder is not None:
        from udewalk.experiments.saved_run import trajectory_arrays, write_run_folder

        names = robot.joint_names if config.whole_body else ()
        files = write_run_folder(
            folder,
            summary,
            trajectory_arrays(data, reference, names),
            lambda: _write_figures(prepared, data, folder, replay=outcome != "interrupted"),
        )
    return WalkResult(
        summary=summary,
        data=data,
        reference=reference,
        files=files,
        followed=prepared.controller.reference,
    )


def _write_figures(
    prepared: PreparedWalk, data: dict[str, Any], folder: RunFolder, *, replay: bool
) -> dict[str, Path]:
    from udewalk.experiments.run_views import write_run_views
    from udewalk.experiments.walk_plots import SteppingFigure

    config, robot = prepared.config, prepared.robot
    stepping = prepared.controller.stepping
    return write_run_views(
        folder.path,
        robot,
        data,
        prepared.reference,
        config.pushes,
        title=f"{robot.name} {config.controller} ({config.plant})",
        replay_title=f"udewalk walk: {robot.name}, {config.controller}",
        plots=config.write_plots,
        replay=config.write_replay and config.whole_body and replay,
        stepping=None
        if stepping is None or not stepping.log
        else SteppingFigure(stepping_summary(stepping, data), prepared.controller.reference),
    )


def known_plants() -> Sequence[str]:
    """Names accepted by ``WalkConfig.plant``."""
    return sorted(WALK_PLANTS)
