"""Push experiments in the full-body dynamics: MuJoCo plant + whole-body inverse dynamics.

A push experiment is a pure force schedule (:func:`push_schedule`) plus the one
run loop (:func:`udewalk.runner.run`): every millisecond the
:class:`~udewalk.walking.WalkingController` (standing: a plan of zero steps;
walking: the walk's plan) reads the measured state, its CoM loop (SFC or
UDE+SFC) computes the horizontal CoM acceleration, the inverse-dynamics QP
turns it into joint torques, and MuJoCo integrates them with the push applied.
The outcome comes from the ground truth (:mod:`udewalk.metrics.balance`):
``recovered`` once balance is regained and held for ``hold_time`` after the
push, ``fell``, ``not_settled`` within the horizon, or ``qp_failed``.

Each result states the push's capture-point bounds beside its outcome
(:func:`udewalk.metrics.capture_bounds.standing_push_bounds`, and
``walking_push_bounds`` on the stance sole of a walk): ``exact`` (the LIPM's DCM
ends on the support edge at the push height), ``exact_at_com`` and the impulsive
estimate ``m omega d / T``. The largest force recovered is searched on a grid by
:func:`udewalk.experiments.push_search.find_max_push_grid` (recovery is not
monotonic in the force).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from udewalk._validation import (
    MAX_RUN_DURATION,
    MAX_STEPS,
    at_most,
    count,
    finite,
    non_negative,
    positive,
)
from udewalk.control import CONTROLLER_KINDS
from udewalk.errors import InvalidParameterError
from udewalk.experiments.saved_run import push_records, write_run_folder
from udewalk.experiments.walk import controller_stepping_summary
from udewalk.experiments.walk_plots import PLOT_FILES
from udewalk.io import RunFolder
from udewalk.metrics.balance import BalanceCriteria, balance_summary, foot_tracks
from udewalk.metrics.capture_bounds import PushBounds, standing_push_bounds, walking_push_bounds
from udewalk.metrics.walk_metrics import FOOT_YAW_KEYS, foot_yaw_metrics
from udewalk.plants.mujoco_plant import FallStatus, MujocoPlant, MujocoPlantOptions
from udewalk.plants.push import Push, PushSchedule
from udewalk.runner import Progress, RunResult, Scenario, run
from udewalk.walking import WalkingConfig, WalkingController
from udewalk.walking.stepping import default_adjuster_config
from udewalk.wholebody.id import InverseDynamicsGains

#: Push start [s] and CoM settling time [s] of a standing run by default.
STANDING_START = 0.5
STANDING_SETTLING_TIME = 0.5

PushPhase = Literal["standing", "walking"]
PUSH_PHASES: tuple[str, ...] = ("standing", "walking")
#: Outcomes of a run.
Outcome = Literal["recovered", "fell", "not_settled", "qp_failed", "error"]


def direction_vector(direction_deg: float) -> NDArray[np.float64]:
    """Horizontal unit vector of a push direction: 0 deg = forward (+x), 90 deg = left (+y)."""
    a = math.radians(finite("direction_deg", direction_deg))
    return np.array([math.cos(a), math.sin(a)])


def push_schedule(
    force: float, direction_deg: float, start: float, duration: float, body: str = "trunk"
) -> PushSchedule:
    """One horizontal push of ``force`` [N] toward ``direction_deg`` on ``body``.

    Args:
        force: Magnitude [N] (>= 0; zero gives an empty schedule).
        direction_deg: Direction in the ground plane [deg], 0 forward, 90 left.
        start: Start time [s].
        duration: Duration [s].
        body: Body pushed (``"trunk"`` is the robot's trunk frame).
    """
    f = non_negative("force", force)
    u = direction_vector(direction_deg)
    if f == 0.0:
        positive("duration", duration)
        return PushSchedule()
    return PushSchedule.of([Push(np.array([f * u[0], f * u[1], 0.0]), start, duration, body)])


@dataclass(frozen=True)
class PushSetup:
    """One push experiment.

    Attributes:
        robot: Robot name (``udewalk.robots.load_robot``).
        controller: ``"sfc"`` or ``"ude-sfc"``.
        force: Push magnitude [N].
        direction_deg: Push direction [deg], 0 forward, 90 left.
        duration: Push duration [s].
        body: Body pushed.
        phase: ``"standing"`` or ``"walking"``.
        start: Push start [s]; None: 0.5 s standing, the middle of the second
            single support walking (time into the walk).
        recovery: Horizon [s] within which balance must be regained and held for
            ``hold_time`` (else ``not_settled``; at least ``hold_time``): after the
            push's end standing; a walking run goes to the walk's end and counts
            the horizon from there.
        hold_time: How long balance must hold to count as recovered [s] (after
            the walk's end for a walking run).
        steps: Number of steps of a walking run.
        settling_time: 2 % settling time of the CoM tracking error [s]; None:
            0.5 s standing, the walk's tuning of the robot walking.
        damping_ratio: Damping ratio of the CoM tracking error.
        filter_time_constant: UDE filter time constant ``tau`` [s].
        anti_windup: Report the QP's achieved CoM acceleration to the UDE.
        gains: Whole-body QP gains; None: the phase's default
            (``InverseDynamicsGains()`` standing,
            :data:`~udewalk.walking.WALKING_GAINS` walking).
        stepping: Reactive stepping (:mod:`udewalk.walking.stepping`); False
            leaves the ankle and the upper body alone against the push.
        use_d_hat: The step adjuster predicts with the UDE estimate as a
            sustained force.
    """

    robot: str = "talos"
    controller: str = "ude-sfc"
    force: float = 0.0
    direction_deg: float = 0.0
    duration: float = 0.1
    body: str = "trunk"
    phase: str = "standing"
    start: float | None = None
    recovery: float = 5.0
    hold_time: float = 1.0
    steps: int = 6
    settling_time: float | None = None
    damping_ratio: float = 1.0
    filter_time_constant: float = 0.005
    anti_windup: bool = True
    gains: InverseDynamicsGains | None = None
    stepping: bool = True
    use_d_hat: bool = False

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLER_KINDS:
            raise InvalidParameterError(
                "controller", self.controller, f"must be one of {list(CONTROLLER_KINDS)}"
            )
        if self.phase not in PUSH_PHASES:
            raise InvalidParameterError("phase", self.phase, f"must be one of {list(PUSH_PHASES)}")
        object.__setattr__(self, "force", non_negative("force", self.force))
        object.__setattr__(self, "direction_deg", finite("direction_deg", self.direction_deg))
        object.__setattr__(self, "duration", positive("duration", self.duration))
        if self.start is not None:
            object.__setattr__(self, "start", non_negative("start", self.start))
        object.__setattr__(self, "recovery", non_negative("recovery", self.recovery))
        object.__setattr__(self, "hold_time", positive("hold_time", self.hold_time))
        # The run's logs are preallocated per tick: bound its simulated time first.
        for name in ("start", "duration", "recovery"):
            if getattr(self, name) is not None:
                at_most(name, getattr(self, name), MAX_RUN_DURATION, "[s] simulated")
        horizon = (0.0 if self.start is None else self.start) + self.duration + self.recovery
        at_most("start + duration + recovery", horizon, MAX_RUN_DURATION, "[s] simulated")
        if self.settling_time is not None:
            object.__setattr__(self, "settling_time", positive("settling_time", self.settling_time))
        steps = count("steps", self.steps, maximum=MAX_STEPS, why="bounds the plan and the logs")
        object.__setattr__(self, "steps", steps)
        object.__setattr__(self, "damping_ratio", positive("damping_ratio", self.damping_ratio))
        object.__setattr__(
            self,
            "filter_time_constant",
            positive("filter_time_constant", self.filter_time_constant),
        )
        if not self.body:
            raise InvalidParameterError("body", self.body, "must name a body")

    @property
    def push_start(self) -> float:
        """Start of the push [s] (the standing default when ``start`` is None)."""
        return STANDING_START if self.start is None else self.start

    @property
    def run_time(self) -> float:
        """Simulated time of a standing run [s]."""
        return self.push_start + self.duration + self.recovery

    def schedule(self) -> PushSchedule:
        """The push of this setup."""
        return push_schedule(
            self.force, self.direction_deg, self.push_start, self.duration, self.body
        )


@dataclass(frozen=True)
class TickTiming:
    """Wall time of the closed loop.

    Attributes:
        ticks: Control ticks run.
        controller_ms: Mean controller time per tick (CoM controller + QP) [ms].
        controller_p95_ms: 95th percentile of the controller time [ms].
        plant_ms: Mean plant time per tick (measurement + MuJoCo step) [ms].
        real_time_factor: Simulated time over wall time of the loop (> 1 is
            faster than real time).
    """

    ticks: int
    controller_ms: float
    controller_p95_ms: float
    plant_ms: float
    real_time_factor: float


@dataclass(frozen=True)
class PushTrace:
    """Time series of a run (one row per tick).

    Attributes:
        t: Time [s], shape (n,).
        p_world_com: Measured CoM [m], shape (n, 3).
        p_ref_com: Reference CoM [m], shape (n, 3).
        d_hat: Disturbance estimate [m/s^2], shape (n, 2).
        a_commanded: Commanded horizontal CoM acceleration [m/s^2], shape (n, 2).
        a_achieved: Horizontal CoM acceleration of the QP [m/s^2], shape (n, 2).
        push_force: True push [N], shape (n, 3).
    """

    t: NDArray[np.float64]
    p_world_com: NDArray[np.float64]
    p_ref_com: NDArray[np.float64]
    d_hat: NDArray[np.float64]
    a_commanded: NDArray[np.float64]
    a_achieved: NDArray[np.float64]
    push_force: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PushRecording:
    """What a push run recorded, for its files (``trajectory.npz``, plots, replay).

    Attributes:
        arrays: The recorded arrays with the plant's constants (``tau_limit``,
            ``friction``, ``sole_bounds``, ``sole_bounds_per_foot``, ``feet``,
            ``joint_position_limits``, ``joint_names``): the keys of
            :mod:`udewalk.experiments.saved_run`.
        reference: The plan followed (standing: zero steps), a ``WalkReference``.
        followed: The reference at the end (a recovery step's), or None.
    """

    arrays: dict[str, Any]
    reference: Any
    followed: Any = None


@dataclass(frozen=True)
class PushResult:
    """The outcome and the figures of one push run.

    Attributes:
        setup: The experiment.
        outcome: ``"recovered"`` (balance regained and held for ``hold_time``),
            ``"fell"``, ``"not_settled"``, ``"qp_failed"`` (with ``failure``
            naming the constraint group) or ``"error"``.
        t_end: Time the run ended [s].
        fall: Fall status of the plant.
        max_com_deviation: Largest horizontal CoM distance to its reference [m].
        com_offset_under_push: Mean horizontal CoM offset from the reference over
            the last 20 % of the push [m], shape (2,).
        force_estimate: ``m d_hat`` averaged over the same window [N], shape (2,).
        push_force: True horizontal push force [N], shape (2,).
        force_estimate_error: ``|m d_hat - F|`` over that window [N].
        max_force_estimate: Largest ``|m d_hat|`` of the run [N].
        bound: The capture-point bounds of this push (exact, at the CoM height,
            impulsive) on the support it meets.
        timing: Wall time of the loop.
        trace: Time series (when recorded).
        balance: The balance decision (``outcome``, ``t_decided``,
            ``time_to_settle``, ``fall_time``, ``fall_reason``), None without one.
        balance_figures: Max base tilt, CoM drop, smallest leg distance, ...
            (:func:`~udewalk.metrics.balance.balance_summary`).
        failure: Time, message and constraint group of a failure, else None.
        stepping: Recovery steps (:func:`~udewalk.walking.stepping.stepping_summary`).
        recording: The recorded arrays and the plan (when recorded), else None.
        files: Files written (``out_dir``), by role (``summary``, ``trajectory``,
            plot names, ``replay``).
    """

    setup: PushSetup
    outcome: str
    t_end: float
    fall: FallStatus
    max_com_deviation: float
    com_offset_under_push: NDArray[np.float64]
    force_estimate: NDArray[np.float64]
    push_force: NDArray[np.float64]
    force_estimate_error: float
    max_force_estimate: float
    bound: PushBounds
    timing: TickTiming
    trace: PushTrace | None = None
    balance: dict[str, Any] | None = None
    balance_figures: dict[str, Any] = field(default_factory=dict)
    failure: dict[str, Any] | None = None
    stepping: dict[str, Any] = field(default_factory=dict)
    recording: PushRecording | None = None
    files: dict[str, str] = field(default_factory=dict)

    @property
    def recovered(self) -> bool:
        """Whether balance was regained and held."""
        return self.outcome == "recovered"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no trace)."""
        return _json_ready(
            {
                "robot": self.setup.robot,
                "controller": self.setup.controller,
                "plant": "mujoco",
                "phase": self.setup.phase,
                "pushes": push_records(self.setup.schedule().pushes),
                "setup": asdict(self.setup),
                "outcome": self.outcome,
                "recovered": self.recovered,
                "failure": self.failure,
                "balance": self.balance,
                "time_to_settle": None if self.balance is None else self.balance["time_to_settle"],
                **self.balance_figures,
                "t_end": self.t_end,
                "fall": {
                    "fallen": self.fall.fallen,
                    "t": _json_float(self.fall.t),
                    "reason": self.fall.reason,
                },
                "max_com_deviation": self.max_com_deviation,
                "com_offset_under_push": self.com_offset_under_push.tolist(),
                "force_estimate": self.force_estimate.tolist(),
                "push_force": self.push_force.tolist(),
                "force_estimate_error": self.force_estimate_error,
                "max_force_estimate": self.max_force_estimate,
                "capture_point_bound": {**asdict(self.bound), "impulse": self.bound.impulse},
                "timing": asdict(self.timing),
                "stepping": self.stepping,
                "files": dict(self.files),
            }
        )


def _json_float(x: float) -> float | None:
    return None if not math.isfinite(x) else x


def _json_ready(value: Any) -> Any:
    """``value`` with NaN and infinities replaced by None (strict JSON)."""
    if isinstance(value, float):
        return _json_float(value)
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v) for v in value]
    return value


def _load(robot_name: str) -> Any:
    from udewalk.robots import load_robot

    return load_robot(robot_name)


class _EndOfPush(NamedTuple):
    offset: NDArray[np.float64]  # CoM minus reference, x-y [m]
    estimate: NDArray[np.float64]  # m d_hat, x-y [N]
    estimate_error: float  # |m d_hat - push| [N]
    push_xy: NDArray[np.float64]  # true push, x-y [N]


def _end_of_push_statistics(
    setup: PushSetup,
    mass: float,
    t: NDArray[np.float64],
    com: NDArray[np.float64],
    com_ref: NDArray[np.float64],
    d_hat: NDArray[np.float64],
) -> _EndOfPush:
    """Statistics over the last 20 % of the push, where a sustained push has reached
    its steady state (NaN if the run ended before)."""
    start = setup.push_start
    push_xy = setup.schedule().force_at(start)[:2]
    window = (t >= start + 0.8 * setup.duration) & (t < start + setup.duration)
    if not np.any(window):
        return _EndOfPush(np.full(2, np.nan), np.full(2, np.nan), math.nan, push_xy)
    offset = np.mean(com[window, :2] - com_ref[window, :2], axis=0)
    estimate = mass * np.mean(d_hat[window], axis=0)
    return _EndOfPush(offset, estimate, float(np.linalg.norm(estimate - push_xy)), push_xy)


def _timing(data: dict[str, Any], wall: float, dt: float) -> TickTiming:
    """Controller and plant time per tick from the run loop's records."""
    ctrl, plant = np.asarray(data["ctrl_time"]), np.asarray(data["plant_time"])
    ticks = int(ctrl.size)
    timed = ticks > 0 and bool(np.all(np.isfinite(ctrl)))
    return TickTiming(
        ticks=ticks,
        controller_ms=1e3 * float(np.mean(ctrl)) if timed else math.nan,
        controller_p95_ms=1e3 * float(np.percentile(ctrl, 95)) if timed else math.nan,
        plant_ms=1e3 * float(np.mean(plant)) if timed else math.nan,
        real_time_factor=ticks * dt / wall if wall > 0 else math.nan,
    )


def _balance_figures(data: dict[str, Any]) -> dict[str, Any]:
    """Max base tilt, CoM drop, foot slip and tilt, smallest leg distance (ground truth)."""
    if len(data["t"]) == 0:
        return {}
    leg = np.asarray(data["min_leg_distance"])
    return balance_summary(
        base_tilt=data["base_tilt"],
        p_world_com=data["com"],
        feet=foot_tracks(data["T_world_soles"], data["feet_in_contact"]),
        min_leg_distance=leg if np.any(np.isfinite(leg)) else None,
    )


#: The files ``run_push(..., out_dir=...)`` writes (older ones it does not rewrite
#: are removed when it starts: :class:`~udewalk.io.RunFolder`'s "remove-stale").
PUSH_OUTPUTS = ("summary.json", "trajectory.npz", *PLOT_FILES, "replay.html")


def run_push(
    setup: PushSetup,
    *,
    robot: Any = None,
    record: bool = False,
    plant_options: MujocoPlantOptions | None = None,
    out_dir: str | Path | None = None,
    write_plots: bool = True,
    write_replay: bool = True,
    progress: Callable[[Progress], None] | None = None,
) -> PushResult:
    """Run one push experiment until its balance is decided, a fall or a QP failure.

    Standing: the :class:`~udewalk.walking.WalkingController` with a plan of
    zero steps (inverse dynamics) on the MuJoCo plant, through the run loop;
    the outcome is ``recovered`` once balance has held for ``hold_time`` after
    the push, ``fell``, ``not_settled`` within ``recovery`` (the horizon) after
    the push, or ``qp_failed`` (:mod:`udewalk.metrics.balance`).

    With ``out_dir``, the run's folder gets what a walk's gets
    (:class:`~udewalk.io.RunFolder`: checked first, ``summary.json`` first and
    last, stale files removed, stops survived): ``summary.json``
    (:meth:`PushResult.to_dict` and ``files``), ``trajectory.npz`` (the schema of
    :mod:`udewalk.experiments.saved_run`), the plots and ``replay.html``. A
    ``KeyboardInterrupt`` (SIGINT, SIGTERM) then writes what was recorded
    (outcome ``"interrupted"``, ``failure`` naming the signal) and is raised again.

    Args:
        setup: The experiment.
        robot: Loaded robot (loaded from ``setup.robot`` when None).
        record: Keep the time series and the recorded arrays in the result
            (always with ``out_dir``).
        plant_options: MuJoCo settings.
        out_dir: Output folder (None writes nothing).
        write_plots: Write the PNG plots into ``out_dir``.
        write_replay: Write ``replay.html`` into ``out_dir``.
        progress: Called about every 0.1 s of simulated time.

    Raises:
        InvalidParameterError: ``out_dir`` cannot be used (before any work).
    """
    folder = None if out_dir is None else RunFolder(out_dir, outputs=PUSH_OUTPUTS)
    if folder is not None:
        folder.check()
    robot = robot if robot is not None else _load(setup.robot)
    if folder is None:
        return _run_push(setup, robot, record, plant_options, progress)
    header = {"robot": robot.name, "controller": setup.controller, "setup": asdict(setup)}
    with folder.running(_json_ready(header)):
        result = _run_push(setup, robot, True, plant_options, progress)
        files = _write_push_folder(folder, result, robot, plots=write_plots, replay=write_replay)
        if result.outcome == "interrupted":
            raise KeyboardInterrupt
    return replace(result, files={k: str(v) for k, v in files.items()})


def _write_push_folder(
    folder: RunFolder, result: PushResult, robot: Any, *, plots: bool, replay: bool
) -> dict[str, Path]:
    """The push's ``trajectory.npz``, final ``summary.json``, plots and replay; the files."""
    from udewalk.experiments.run_views import write_run_views
    from udewalk.experiments.saved_run import trajectory_arrays
    from udewalk.experiments.walk_plots import SteppingFigure

    recording = result.recording
    if recording is None:
        raise ValueError("a push run writes its folder from its recording")
    data, setup = recording.arrays, result.setup
    summary = result.to_dict()
    if result.outcome == "interrupted" and summary["failure"] is None:
        summary["failure"] = folder.interruption(float(data["t"][-1]) if len(data["t"]) else None)
    pushes = setup.schedule().pushes
    stepping = (
        SteppingFigure(result.stepping, recording.followed)
        if result.stepping.get("steps") and recording.followed is not None
        else None
    )
    arrays = trajectory_arrays(data, recording.reference, robot.joint_names)
    return write_run_folder(
        folder,
        summary,
        arrays,
        lambda: write_run_views(
            folder.path,
            robot,
            data,
            recording.reference,
            pushes,
            title=f"{robot.name} {setup.controller} ({setup.phase} push, mujoco)",
            replay_title=f"udewalk push: {robot.name}, {setup.controller}, {setup.phase}",
            plots=plots,
            replay=replay and result.outcome != "interrupted",
            stepping=stepping,
        ),
    )


def _run_push(
    setup: PushSetup,
    robot: Any,
    record: bool,
    plant_options: MujocoPlantOptions | None,
    progress: Callable[[Progress], None] | None,
) -> PushResult:
    if setup.phase == "walking":
        return _run_walking_push(setup, robot, record=record, progress=progress)
    controller = WalkingController(
        robot,
        WalkingConfig(
            controller=setup.controller,
            mode="dynamics",
            steps=0,
            settling_time=STANDING_SETTLING_TIME
            if setup.settling_time is None
            else setup.settling_time,
            damping_ratio=setup.damping_ratio,
            filter_time_constant=setup.filter_time_constant,
            com_height=robot.com_height,
            dt=1e-3,
            anti_windup=setup.anti_windup,
            gains=setup.gains,
            stepping=setup.stepping,
            step_adjuster=_step_adjuster(robot, setup),
        ),
    )
    plant = MujocoPlant(robot, setup.schedule(), options=plant_options)
    bound = standing_push_bounds(robot, setup.direction_deg, setup.duration, setup.body)
    push_end = setup.push_start + setup.duration
    scenario = Scenario(
        duration=push_end,
        balance_from=push_end,
        criteria=_criteria(setup),
        name="standing push",
    )
    result = run(controller, plant, scenario, progress=progress)
    data = result.recorder.arrays()
    pushed = _push_result(setup, robot, result.outcome, result, data, bound, plant.dt, record)
    limits = _limit_figures(robot, data, plant)  # what `push --strict` fails on
    recording = None
    if record:
        data.update(_plant_constants(robot, plant))
        recording = PushRecording(data, controller.nominal_reference, controller.reference)
    feet = foot_yaw_metrics(
        data["t"],
        data["T_world_soles"],
        data["feet_in_contact"],
        controller.nominal_reference,
        data["support"],
    )
    return replace(
        pushed,
        stepping=controller_stepping_summary(controller, data),
        balance_figures={**pushed.balance_figures, **limits, **feet},
        recording=recording,
    )


def _plant_constants(robot: Any, plant: MujocoPlant) -> dict[str, Any]:
    """The constants ``trajectory.npz`` holds beside a MuJoCo run's arrays (a walk's too)."""
    from udewalk.metrics.walk_metrics import SoleGeometry
    from udewalk.runner import FEET

    foot = robot.spec.foot
    return {
        "tau_limit": np.asarray(plant.tau_limit),
        "friction": np.array(float(plant.options.friction)),
        "sole_bounds": SoleGeometry(foot.length, foot.width, tuple(foot.offset)).bounds(),
        "sole_bounds_per_foot": np.stack(  # (foot, axis, (min, max)): each foot's own
            [SoleGeometry(r.length, r.width, tuple(r.offset)).bounds() for r in foot.rectangles]
        ),
        "feet": np.array(FEET),
        "joint_position_limits": np.stack(  # [rad], (2, nu): lower, upper
            [robot.model.lowerPositionLimit[7:], robot.model.upperPositionLimit[7:]]
        ),
        "joint_names": np.array(robot.joint_names),
    }


def _limit_figures(robot: Any, data: dict[str, Any], plant: MujocoPlant) -> dict[str, Any]:
    """Joint position, velocity and torque limit and friction-cone violation counts."""
    from udewalk.metrics.walk_metrics import (
        friction_cone_check,
        joint_feasibility,
        torque_limit_check,
    )

    if len(data["t"]) == 0:
        return {}
    joints = joint_feasibility(
        np.asarray(data["q"]),
        plant.dt,
        tuple(robot.joint_names),
        robot.position_lower,
        robot.position_upper,
        robot.velocity_limit,
    )
    torque = torque_limit_check(data["tau"], plant.tau_limit, robot.joint_names)
    cone = friction_cone_check(data["contact_force"], data["touching"], plant.options.friction)
    return {
        "joint_position_violations": joints.position_violations,
        "joint_velocity_violations": joints.velocity_violations,
        "torque_limit_violations": torque.violations,
        "friction_cone_violations": cone.violations,
    }


def _step_adjuster(robot: Any, setup: PushSetup) -> Any:
    """The robot's step-adjuster settings with the setup's ``use_d_hat``."""
    return default_adjuster_config(robot, use_d_hat=setup.use_d_hat)


def _push_result(
    setup: PushSetup,
    robot: Any,
    outcome: str,
    result: RunResult,
    data: dict[str, Any],
    bound: PushBounds,
    dt: float,
    record: bool,
) -> PushResult:
    t, com, com_ref, d_hat = (np.asarray(data[k]) for k in ("t", "com", "com_ref", "d_hat"))
    failure = result.failure or {}
    fall = (
        FallStatus(True, float(failure.get("t", math.nan)), str(failure.get("message", "")))
        if outcome == "fell"
        else FallStatus()
    )
    offset, estimate, estimate_error, push_xy = _end_of_push_statistics(
        setup, robot.mass, t, com, com_ref, d_hat
    )
    ticks = int(t.size)
    trace = (
        PushTrace(
            t,
            com,
            com_ref,
            d_hat,
            np.asarray(data["a_commanded"]),
            np.asarray(data["a_achieved"]),
            np.asarray(data["push_force"]),
        )
        if record
        else None
    )
    return PushResult(
        setup=setup,
        outcome=outcome,
        t_end=float(t[-1] + dt) if ticks else 0.0,
        fall=fall,
        max_com_deviation=float(np.max(np.linalg.norm(com[:, :2] - com_ref[:, :2], axis=1)))
        if ticks
        else math.nan,
        com_offset_under_push=offset,
        force_estimate=estimate,
        push_force=push_xy,
        force_estimate_error=estimate_error,
        max_force_estimate=float(robot.mass * np.max(np.linalg.norm(d_hat, axis=1)))
        if ticks
        else math.nan,
        bound=bound,
        timing=_timing(data, result.wall, dt),
        trace=trace,
        balance=None if result.balance is None else result.balance.as_dict(),
        balance_figures=_balance_figures(data),
        failure=result.failure,
    )


def _walking_start(robot: Any) -> float:
    """The middle of the second single support of the walk of ``robot`` [s]."""
    from udewalk.experiments.walk_tuning import default_tuning

    gait = default_tuning(robot).gait
    single, double = gait.single_support_duration, gait.double_support_duration
    return gait.startend_double_support_duration + single + double + 0.5 * single


def _criteria(setup: PushSetup) -> BalanceCriteria:
    """How the push's balance is decided: held ``hold_time`` within ``recovery`` of
    the push's end standing, of the walk's last step walking."""
    return BalanceCriteria(hold_time=setup.hold_time, horizon=max(setup.recovery, setup.hold_time))


def _run_walking_push(
    setup: PushSetup,
    robot: Any,
    *,
    record: bool = False,
    progress: Callable[[Progress], None] | None = None,
) -> PushResult:
    """A push during a walk: the walk on the MuJoCo plant, pushed once, through the run loop.

    ``recovered`` when the walk completes and balance then holds (the walk's
    own outcome ``completed``); else the walk's failure.
    """
    from udewalk.experiments.walk import WalkConfig, run_walk

    if setup.start is None:
        setup = replace(setup, start=round(_walking_start(robot), 3))
    config = WalkConfig(
        robot=setup.robot,
        controller=setup.controller,
        steps=setup.steps,
        pushes=setup.schedule().pushes,
        plant="mujoco",
        settling_time=setup.settling_time,
        damping_ratio=setup.damping_ratio,
        filter_time_constant=setup.filter_time_constant,
        write_plots=False,
        write_replay=False,
        stepping=setup.stepping,
        use_d_hat=setup.use_d_hat,
        balance=_criteria(setup),
        gains=setup.gains,
    )
    walk = run_walk(config, progress=progress)
    # The bound of a walk: the stance sole of the planned support at the push.
    feet = {side: robot.spec.foot.rectangle(side) for side in ("left", "right")}
    bound = walking_push_bounds(
        walk.reference,
        robot.mass,
        setup.push_start,
        setup.direction_deg,
        setup.duration,
        rectangles=feet,
    )
    outcome = {"completed": "recovered"}.get(walk.outcome, walk.outcome)
    balance = walk.summary.get("balance")
    if balance is not None and balance.get("settled_at") is not None:
        # The walk decides its balance from its last step on: the time to settle
        # of a push counts from the push's end, as standing.
        push_end = max(p.end for p in setup.schedule().pushes)
        balance = {**balance, "time_to_settle": balance["settled_at"] - push_end}
    run_result = RunResult(
        outcome=outcome,
        failure=walk.summary.get("failure"),
        balance=None,
        recorder=None,  # type: ignore[arg-type]
        wall=float(walk.summary.get("wall_s", math.nan)),
        initial_base_height=math.nan,
    )
    result = _push_result(setup, robot, outcome, run_result, walk.data, bound, 1e-3, record)
    limits = {  # what `push --strict` fails on, as the walk counted them
        key: walk.summary.get(key)
        for key in (
            "joint_position_violations",
            "joint_velocity_violations",
            "torque_limit_violations",
            "friction_cone_violations",
        )
    }
    return replace(
        result,
        balance=balance,
        stepping=walk.summary.get("stepping", {}),
        balance_figures={
            **result.balance_figures,
            **limits,
            **{key: walk.summary.get(key) for key in FOOT_YAW_KEYS},
        },
        recording=PushRecording(walk.data, walk.reference, walk.followed) if record else None,
    )
