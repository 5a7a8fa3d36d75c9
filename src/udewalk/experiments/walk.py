"""Walk a humanoid: footsteps, CoM/ZMP plan, UDE+SFC (or SFC) on a plant, whole-body IK.

The pipeline of ``udewalk walk``:

1. PlaCo's footstep planner places ``steps`` steps of ``step_length``;
2. PlaCo's walk pattern generator plans the CoM and ZMP over the whole walk,
   and the ZMP is checked densely against the support polygons
   (:class:`~udewalk.errors.PlanningError` if it leaves them);
3. at every control tick the CoM controller tracks that reference on the plant
   (the LIPM, pushed by the schedule; its ZMP clamped to the support polygon
   and the applied acceleration reported back so the UDE does not wind up);
4. the whole-body IK maps the plant's CoM (x, y; the plan's height), the
   swing foot and the trunk to joint positions, switching single and double
   support at each footstep.

On the MuJoCo plant (``plant="mujoco"``) step 3 runs on the rigid body: the
command becomes the CoM task's acceleration in the whole-body inverse dynamics,
whose torques MuJoCo integrates; the summary then adds the fall, torque-limit
and friction-cone checks, the push-force estimation error and the loop's
timing (:mod:`udewalk.experiments.walk_dynamics`).

A run writes ``summary.json`` (at the start, then with the results),
``trajectory.npz``, four plots (seven on MuJoCo: contact forces, CoPs and
torques as well) and ``replay.html`` into its output folder; the trajectories
and the summary are also written when the run is interrupted or the robot
fails.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import placo

from udewalk._validation import (
    MAX_DT,
    MAX_RUN_DURATION,
    MAX_STEPS,
    at_most,
    count,
    finite,
    positive,
)
from udewalk.control import CONTROLLER_KINDS, ComController
from udewalk.errors import InvalidParameterError
from udewalk.experiments.walk_dynamics import DynamicsRecorder, dynamics_summary
from udewalk.experiments.walk_plants import (
    WALK_PLANTS,
    RobotFailureError,
    WalkSetup,
    check_plant,
    make_walk_plant,
)
from udewalk.experiments.walk_record import (
    ZMP_TOLERANCE,
    WalkRecorder,
    joint_feasibility,
    rms,
    zmp_margins,
)
from udewalk.experiments.walk_tuning import WalkTuning, default_tuning
from udewalk.io import RunFolder
from udewalk.metrics.multibody_zmp import ZMP_MULTIBODY_KEYS, kinematic_walk_zmp_metrics
from udewalk.model import LipmParameters
from udewalk.planning.base import STANCE_CODES, WalkReference
from udewalk.planning.placo_planner import PlacoWalkPlanner
from udewalk.plants.push import Push, PushSchedule
from udewalk.robots import Robot, list_specs, load_robot
from udewalk.robots.spec import GaitOverrides
from udewalk.viewers.base import Viewer
from udewalk.wholebody.ik import IkSettings, WalkIk

#: The files a walk writes into its folder (older ones a run does not rewrite are
#: removed when it starts: :class:`~udewalk.io.RunFolder`'s "remove-stale" policy).
WALK_OUTPUTS = (
    "summary.json",
    "trajectory.npz",
    "com.png",
    "zmp.png",
    "zmp_top.png",
    "disturbance.png",
    "contact_forces.png",
    "cop.png",
    "torques.png",
    "replay.html",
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
            takes two thirds of the robot's step-length limit.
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
        whole_body: Map the CoM to joint trajectories with the IK (off only
            for fast studies of the reduced loop).
        write_plots: Write the PNG figures.
        write_replay: Write ``replay.html``.
    """

    robot: str
    controller: str = "ude-sfc"
    steps: int = 10
    step_length: float | None = None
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

    def __post_init__(self) -> None:
        if isinstance(self.robot, os.PathLike):
            object.__setattr__(self, "robot", os.fspath(self.robot))
        if not isinstance(self.robot, str) or not self.robot:
            raise InvalidParameterError("robot", self.robot, "must name a robot")
        if not isinstance(self.gait, GaitOverrides):
            raise InvalidParameterError("gait", self.gait, "must be a GaitOverrides")
        if self.controller not in CONTROLLER_KINDS:
            raise InvalidParameterError(
                "controller", self.controller, f"must be one of {list(CONTROLLER_KINDS)}"
            )
        steps = count("steps", self.steps, maximum=MAX_STEPS, why="the plan is one QP per walk")
        object.__setattr__(self, "steps", steps)
        if self.step_length is not None:
            length = finite("step_length", self.step_length)
            if length < 0.0:
                raise InvalidParameterError("step_length", self.step_length, "must be >= 0")
            object.__setattr__(self, "step_length", length)
        object.__setattr__(self, "pushes", PushSchedule.of(self.pushes).pushes)
        for i, push in enumerate(self.pushes):
            if not isinstance(push, Push):
                raise InvalidParameterError(f"pushes[{i}]", push, "must be a Push")
        check_plant(self.plant)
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


@dataclass(frozen=True)
class WalkProgress:
    """Progress of a running walk (for a progress line).

    Attributes:
        t: Simulated time [s].
        t_end: Duration of the walk [s].
        wall: Wall time since the loop started [s].
    """

    t: float
    t_end: float
    wall: float

    @property
    def fraction(self) -> float:
        """Fraction done, in [0, 1]."""
        return min(1.0, self.t / self.t_end) if self.t_end > 0 else 1.0


@dataclass(frozen=True, eq=False)
class WalkResult:
    """A finished (or failed, or interrupted) walk.

    Attributes:
        summary: The metrics, as written to ``summary.json``.
        data: The recorded arrays, as written to ``trajectory.npz``.
        reference: The planned walk.
        files: Files written, by role.
    """

    summary: dict[str, Any]
    data: dict[str, Any]
    reference: WalkReference
    files: dict[str, Path] = field(default_factory=dict)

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
        setup: Plant inputs (PlaCo robot in its start pose, IK, reference, ...).
        controller: The CoM controller.
    """

    config: WalkConfig
    robot: Robot
    tuning: WalkTuning
    step_length: float
    setup: WalkSetup
    controller: ComController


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


def prepare_walk(config: WalkConfig) -> PreparedWalk:
    """Validate ``config`` against the robot, and build the plan, IK and controller.

    Raises:
        InvalidParameterError: Unknown robot, a step longer than the robot's
            limit, a push outside the walk's duration.
        PlanningError: The planned ZMP leaves the support polygon.
        SolverError: The IK cannot reach the initial pose.
    """
    robot = load_walk_robot(config.robot)
    tuning = default_tuning(robot, config.gait)
    gait = tuning.gait
    if config.step_length is None:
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
    duration = gait.walk_duration(config.steps)
    if not duration <= MAX_RUN_DURATION:  # the logs are preallocated per tick
        raise InvalidParameterError(
            "steps",
            config.steps,
            f"the walk would last {duration:g} s, more than {MAX_RUN_DURATION:g} s",
        )
    PushSchedule.of(config.pushes).check_within(duration)
    tuning = WalkTuning(
        gait,
        tuning.settling_time if config.settling_time is None else config.settling_time,
        config.damping_ratio,
        tuning.filter_time_constant
        if config.filter_time_constant is None
        else config.filter_time_constant,
    )

    placo_robot = robot.make_placo_robot()
    placo.seed(0)  # reach_initial_pose adds random noise: runs repeat bit for bit
    ik = WalkIk(placo_robot, IkSettings(dt=config.dt))
    T_world_left = placo.flatten_on_floor(placo_robot.get_T_world_left())
    ik.reach_initial_pose(T_world_left, gait.feet_spacing, gait.com_height, gait.trunk_pitch)
    planner = PlacoWalkPlanner(placo_robot, gait, config.footstep_planner, check_dt=config.dt)
    reference = planner.plan(config.steps, step_length)

    params = LipmParameters(mass=robot.mass, com_height=gait.com_height)
    controller = ComController.create(
        config.controller,
        params,
        settling_time=tuning.settling_time,
        damping_ratio=tuning.damping_ratio,
        filter_time_constant=tuning.filter_time_constant,
        dt=config.dt,
    )
    setup = WalkSetup(
        robot=robot,
        placo_robot=placo_robot,
        ik=ik if config.whole_body else None,
        reference=reference,
        params=params,
        dt=config.dt,
        pushes=PushSchedule.of(config.pushes),
    )
    return PreparedWalk(config, robot, tuning, step_length, setup, controller)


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
    config = prepared.config
    setup = prepared.setup
    reference = setup.reference
    controller = prepared.controller
    plant = make_walk_plant(config.plant, setup)
    show_footsteps = getattr(viewer, "show_footsteps", None)
    if show_footsteps is not None:
        show_footsteps(
            list(reference.footstep_plan.T_world_soles), reference.foot_length, reference.foot_width
        )
    dt = config.dt
    n_ticks = int(round((reference.t_end - reference.t_start) / dt)) + 1
    nq = prepared.robot.nq if config.whole_body else 0
    recorder = WalkRecorder(n_ticks, nq)
    dynamics = plant.dynamics_recorder(n_ticks)
    outcome, failure = "completed", None
    progress_every = max(1, int(round(0.1 / dt)))
    wall_start = time.perf_counter()
    try:
        for k in range(n_ticks):
            t = reference.t_start + k * dt
            sample = reference.sample(t)
            tick_start = time.perf_counter()
            measured = plant.measure_com()
            measure_end = time.perf_counter()
            command = controller.step(
                measured.p_world_com[:2],
                measured.v_world_com[:2],
                sample.p_world_com[:2],
                sample.v_world_com[:2],
                sample.a_world_com[:2],
            )
            com_control_time = time.perf_counter() - measure_end
            tick = plant.step(command, sample)
            if dynamics is not None and tick.dynamics is not None:
                dynamics.add(
                    tick.dynamics,
                    ctrl_time=com_control_time + tick.dynamics.controller_time,
                    plant_time=(measure_end - tick_start) + tick.dynamics.plant_time,
                )
            controller.report_applied(tick.acceleration_applied)
            recorder.add(
                t=t,
                q=tick.q,
                com=tick.p_world_com,
                com_ref=sample.p_world_com,
                com_wholebody=tick.p_world_com_wholebody,
                zmp=tick.zmp_applied,
                zmp_cmd=tick.zmp_commanded,
                zmp_ref=sample.p_world_zmp,
                stance=sample.phase.stance,
                d=tick.disturbance,
                d_hat=command.d_hat,
                clamped=tick.clamped,
                wholebody_com_error=tick.wholebody_com_error,
                wholebody_solve_time=tick.wholebody_solve_time,
            )
            if viewer is not None and tick.q is not None:
                viewer.show(
                    t, tick.q, p_world_com=tick.p_world_com, p_world_com_ref=sample.p_world_com
                )
            if progress is not None and k % progress_every == 0:
                progress(WalkProgress(t, reference.t_end, time.perf_counter() - wall_start))
    except RobotFailureError as exc:
        outcome, failure = exc.outcome, {"t": exc.t, "message": str(exc)}
    except KeyboardInterrupt:
        outcome = "interrupted"
        wall = time.perf_counter() - wall_start
        _finish(prepared, recorder, dynamics, summary, outcome, None, wall, folder)
        raise
    if progress is not None:
        progress(
            WalkProgress(
                recorder.t[max(recorder.n - 1, 0)],
                reference.t_end,
                time.perf_counter() - wall_start,
            )
        )
    wall = time.perf_counter() - wall_start
    return _finish(prepared, recorder, dynamics, summary, outcome, failure, wall, folder)


def _summary_header(prepared: PreparedWalk) -> dict[str, Any]:
    config, tuning, robot = prepared.config, prepared.tuning, prepared.robot
    reference = prepared.setup.reference
    gains = prepared.controller.axes[0].gains
    check = getattr(reference, "zmp_check", None)
    return {
        "robot": robot.name,
        "controller": config.controller,
        "plant": config.plant,
        "steps": reference.footstep_plan.steps,
        "step_length_m": prepared.step_length,
        "pushes": [
            {
                "t": p.start,
                "duration": p.duration,
                "force_in_world": p.force_in_world.tolist(),
                "body": p.body,
            }
            for p in config.pushes
        ],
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
    }


def _finish(
    prepared: PreparedWalk,
    recorder: WalkRecorder,
    dynamics: DynamicsRecorder | None,
    header: dict[str, Any],
    outcome: str,
    failure: dict[str, Any] | None,
    wall: float,
    folder: RunFolder | None,
) -> WalkResult:
    config, robot = prepared.config, prepared.robot
    reference = prepared.setup.reference
    data: dict[str, Any] = recorder.arrays()
    n = recorder.n
    t = data["t"]
    dt = config.dt
    summary = dict(header)
    summary["outcome"] = outcome
    summary["failure"] = failure
    summary["ticks"] = n
    summary["t_end_s"] = float(t[-1]) if n else 0.0
    com_xy, ref_xy = data["com"][:, :2], data["com_ref"][:, :2]
    summary["distance_m"] = float(np.linalg.norm(com_xy[-1] - com_xy[0])) if n else 0.0
    error = com_xy - ref_xy
    summary["com_tracking_rms_m"] = rms(error)
    summary["com_tracking_max_m"] = float(np.max(np.linalg.norm(error, axis=1))) if n else math.nan
    ik_errors = data["wholebody_com_error"]
    has_ik = config.whole_body and n > 0 and bool(np.any(np.isfinite(ik_errors)))
    summary["ik_com_error_max_m"] = float(np.nanmax(ik_errors)) if has_ik else None
    margins = zmp_margins(reference, t, data["zmp"])
    summary["zmp_outside_support_s"] = float(np.count_nonzero(margins < -ZMP_TOLERANCE)) * dt
    summary["zmp_min_margin_m"] = float(margins.min()) if n else math.nan
    summary["zmp_clamped_s"] = float(np.count_nonzero(data["clamped"])) * dt
    # The whole-body ZMP of the IK's motion (a kinematic plant's walk; MuJoCo has forces).
    kinematic = config.plant != "mujoco" and has_ik
    summary.update(
        kinematic_walk_zmp_metrics(robot.model, t, data["q"], reference, dt)
        if kinematic
        else dict.fromkeys(ZMP_MULTIBODY_KEYS)
    )
    if has_ik:
        feasibility = joint_feasibility(
            data["q"],
            dt,
            robot.joint_names,
            robot.position_lower,
            robot.position_upper,
            robot.velocity_limit,
        )
        summary["joint_position_violations"] = feasibility.position_violations
        summary["joint_velocity_violations"] = feasibility.velocity_violations
        summary["max_joint_velocity_ratio"] = feasibility.max_velocity_ratio
        summary["max_joint_velocity_joint"] = feasibility.worst_velocity_joint
    else:
        summary["joint_position_violations"] = None
        summary["joint_velocity_violations"] = None
    summary["d_hat_rms_error"] = rms(data["d_hat"] - data["d"])
    summary["d_rms"] = rms(data["d"])
    summary["wall_s"] = wall
    solve_times = data["wholebody_solve_time"]
    summary["ik_ms_median"] = float(np.nanmedian(solve_times) * 1e3) if has_ik else None
    if dynamics is not None:
        summary["fell"] = outcome == "fell"
        summary["fall_time_s"] = failure["t"] if outcome == "fell" and failure else None
        dynamics_data = dynamics.arrays()
        summary.update(
            dynamics_summary(
                dynamics_data,
                t=t[: dynamics.n],
                d_hat=data["d_hat"][: dynamics.n],
                mass=robot.mass,
                joint_names=robot.joint_names,
                sole=dynamics.sole,
                pushes=config.pushes,
                estimates_disturbance=config.controller != "sfc",
                loop_wall=wall,
                dt=dt,
            )
        )
        data.update(dynamics_data)
    files: dict[str, Path] = {}
    if folder is not None:
        with folder.finalizing():  # signals wait: the trajectory and summary are complete
            files = _write_trajectory(prepared, data, folder)
            summary["files"] = {k: str(v) for k, v in files.items()}
            folder.finish(summary)
        try:
            files.update(_write_figures(prepared, data, folder, replay=outcome != "interrupted"))
        finally:  # the summary lists what was written, also when a signal cut the figures
            summary["files"] = {k: str(v) for k, v in files.items()}
            folder.finish(summary)
    return WalkResult(summary=summary, data=data, reference=reference, files=files)


def _write_trajectory(
    prepared: PreparedWalk, data: dict[str, Any], folder: RunFolder
) -> dict[str, Path]:
    config, robot = prepared.config, prepared.robot
    reference = prepared.setup.reference
    files: dict[str, Path] = {"summary": folder.summary_path}
    arrays = dict(data)
    arrays["footsteps"] = reference.footstep_plan.T_world_soles
    arrays["phases"] = np.array(
        [[p.t_start, p.t_end, STANCE_CODES[p.stance]] for p in reference.phases]
    )
    arrays["joint_names"] = np.array(robot.joint_names if config.whole_body else ())
    arrays["support_codes"] = np.array([f"{v}={k}" for k, v in STANCE_CODES.items()])
    files["trajectory"] = folder.write_npz("trajectory.npz", arrays)
    return files


def _write_figures(
    prepared: PreparedWalk, data: dict[str, Any], folder: RunFolder, *, replay: bool
) -> dict[str, Path]:
    config, robot = prepared.config, prepared.robot
    reference = prepared.setup.reference
    out = folder.path
    files: dict[str, Path] = {}
    if len(data["t"]) < 2:
        return files
    title = f"{robot.name} {config.controller} ({config.plant})"
    if config.write_plots:
        from udewalk.experiments.walk_plots import write_walk_plots

        for path in write_walk_plots(out, data, reference, config.pushes, title):
            files[path.stem] = path
        if "tau" in data:
            from udewalk.experiments.walk_plots import write_dynamics_plots

            for path in write_dynamics_plots(out, data, robot.joint_names, config.pushes, title):
                files[path.stem] = path
    if config.write_replay and config.whole_body and replay:
        files.update(_write_replay(prepared, data, out))
    return files


def _write_replay(prepared: PreparedWalk, data: dict[str, Any], out: Path) -> dict[str, Path]:
    from udewalk.viewers import PushMarker, write_replay_html

    robot = prepared.robot
    reference = prepared.setup.reference
    replay = write_replay_html(
        out / "replay.html",
        robot.model,
        robot.visual_model,
        data["t"],
        data["q"].T,
        footsteps=list(reference.footstep_plan.T_world_soles),
        foot_length=reference.foot_length,
        foot_width=reference.foot_width,
        com=data["com_wholebody"].T,
        com_ref=data["com_ref"].T,
        pushes=[PushMarker.from_push(p) for p in prepared.config.pushes],
        title=f"udewalk walk: {robot.name}, {prepared.config.controller}",
    )
    return {"replay": replay.path}


def known_plants() -> Sequence[str]:
    """Names accepted by ``WalkConfig.plant``."""
    return sorted(WALK_PLANTS)
