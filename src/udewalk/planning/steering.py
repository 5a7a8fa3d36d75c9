"""Velocity commands: footsteps from ``(vx, vy, yaw_rate)``, constant or scheduled.

A walk steered by a velocity command moves a *heading frame* ``H`` (the midpoint
of the soles, x forward, yaw of the walk) by one increment per step,

.. math::

    H_k = H_{k-1} \\, \\Delta_k, \\qquad
    \\Delta_k = (dx, dy, d\\theta) = (v_x, v_y, \\dot\\psi) \\, T,

composed in SE(2) (translation in ``H_{k-1}``'s axes, then the turn), where ``T``
is the step period (single plus double support) and the command is the one in
force when step ``k`` lifts off. The increments are clamped to the robot's step
limits (:class:`StepLimits`: ``max_step_length``, ``max_lateral_step``,
``max_step_turn`` of its spec), after a command faster than the fastest gait
measured feasible (``max_speed``, the spec's last ``walking.gait_by_speed`` row) has
had its ``(vx, vy)`` scaled down to that speed; each clamping is reported.

Footstep ``k`` (``1 <= k < N``) puts its side's sole at ``H_k`` shifted by half the
feet spacing to its side; a sole on the side the walk moves sideways to is
shifted by ``dy`` more, so that side steps open the feet to ``spacing + 2 dy`` and
close them back to ``spacing`` (never closer). A footstep whose sole would come
within 2 cm of the other sole (the toe or heel of a tight turn) moves outward until
it does not.

A step must also leave room for the swing: on its way from its previous footstep to
the new one (PlaCo's swing foot: a straight line, its yaw turning in proportion,
:func:`swing_clearance`) the swing sole keeps ``min_swing_gap`` (1 cm) from the
stance sole. This couples ``dx``, ``dy`` and ``dtheta``: a long step that also turns
swings its toe into the stance foot's heel (Talos, 0.25 m and 0.3 rad a step: 21 mm
into it, the feet collide in MuJoCo), so the turn a step may take shrinks as the
step lengthens. A command whose steps do not keep it has its increment
``(dx, dy, dtheta)`` scaled down, all three by one factor (the path keeps its
turning radius ``dx / dtheta``), to the largest that does, and the warning says so.
The last step brings the feet
side by side, the feet spacing beside the last footstep, as the straight
planner does: ``N`` steps move the heading by ``N - 1`` increments (a side-stepping
walk ends ``dy / 2`` further when its last increment opened the feet).

**Gait timing per step.** Given a :class:`GaitTable` (the spec's
``walking.gait_by_speed`` rows), each step takes the row of its own command's
planar speed (after the speed clamp): its single support, the double support
after it and its swing height, and ``T`` above is that row's step period. The
first double support is the row of the command in force at ``t = 0``, the last
one that of the last step. Step ``k + 1`` lifts off ``T_k`` after step ``k``, so a
schedule's slow segments walk slow steps and its fast ones fast steps
(:class:`WalkTiming`, which PlaCo's generator follows support by support). The
CoM height is the walk's, whatever the rows.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite, finite_array, non_negative, positive
from udewalk.errors import InvalidParameterError
from udewalk.planning.footsteps import Footstep, FootstepPlan, Side
from udewalk.planning.gait import FOOTSTEP_OVERLAP_MARGIN

#: Most commands in one schedule.
MAX_SCHEDULE_COMMANDS = 1000
#: Smallest distance between the soles of a double support [m]: PlaCo's footstep
#: planners keep two soles grown by 1 cm each from overlapping.
SOLE_GAP = 2.0 * FOOTSTEP_OVERLAP_MARGIN
#: Smallest distance between the swing sole, anywhere on its way, and the stance
#: sole [m] (one sole's PlaCo margin). Talos' circle at 0.2 m/s and 0.2 rad/s swings
#: 13.6 mm from the stance sole and walks in MuJoCo; 0.25 m/s with 0.3 rad/s swings
#: 21 mm into it and the feet collide.
SWING_GAP = FOOTSTEP_OVERLAP_MARGIN
#: Points along a swing at which :func:`swing_clearance` measures the gap.
SWING_SAMPLES = 401
#: Bisection steps of the factor that scales a command's steps down to keep the
#: swing clearance (the factor to 2**-14).
_SCALE_BISECTIONS = 14


def _all_of(name: str, items: Sequence[object], kind: type) -> None:
    """Raise unless every item of ``items`` (the parameter ``name``) is a ``kind``."""
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise InvalidParameterError(f"{name}[{i}]", item, f"must be a {kind.__name__}")


def _increasing(name: str, values: Sequence[float], word: str) -> tuple[float, ...]:
    """``values`` checked finite, >= 0 and increasing (errors name ``name[i]``)."""
    checked = tuple(non_negative(f"{name}[{i}]", v) for i, v in enumerate(values))
    for i in range(1, len(checked)):
        if checked[i] <= checked[i - 1]:
            raise InvalidParameterError(
                f"{name}[{i}]", checked[i], f"must be {word} {name}[{i - 1}]={checked[i - 1]}"
            )
    return checked


@dataclass(frozen=True)
class VelocityCommand:
    """A walking velocity in the robot's heading frame.

    Attributes:
        vx: Forward velocity [m/s].
        vy: Lateral velocity, to the left [m/s].
        yaw_rate: Turning rate, counter-clockwise [rad/s].
    """

    vx: float = 0.0
    vy: float = 0.0
    yaw_rate: float = 0.0

    def __post_init__(self) -> None:
        for name in ("vx", "vy", "yaw_rate"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))

    @property
    def speed(self) -> float:
        """Planar speed ``|(vx, vy)|`` [m/s]."""
        return math.hypot(self.vx, self.vy)

    def as_dict(self) -> dict[str, float]:
        """``{"vx", "vy", "yaw_rate"}``."""
        return {"vx": self.vx, "vy": self.vy, "yaw_rate": self.yaw_rate}


@dataclass(frozen=True)
class CommandSchedule:
    """Velocity commands, each held from its time until the next one's.

    Before the first time the command is zero (stand in place).

    Attributes:
        times: Start time of each command [s], increasing, >= 0.
        commands: The commands.
    """

    times: tuple[float, ...]
    commands: tuple[VelocityCommand, ...]

    def __post_init__(self) -> None:
        for name in ("times", "commands"):
            if not isinstance(getattr(self, name), Sequence):
                raise InvalidParameterError(name, getattr(self, name), "must be a sequence")
        times, commands = tuple(self.times), tuple(self.commands)
        if not commands:
            raise InvalidParameterError("commands", commands, "needs at least one command")
        if len(commands) > MAX_SCHEDULE_COMMANDS:
            raise InvalidParameterError(
                "commands", len(commands), f"must be at most {MAX_SCHEDULE_COMMANDS}"
            )
        if len(times) != len(commands):
            raise InvalidParameterError(
                "times", len(times), f"needs one time per command ({len(commands)})"
            )
        checked = _increasing("times", times, "after")
        _all_of("commands", commands, VelocityCommand)
        object.__setattr__(self, "times", checked)
        object.__setattr__(self, "commands", commands)

    @classmethod
    def constant(cls, command: VelocityCommand) -> CommandSchedule:
        """One command held from ``t = 0``."""
        return cls((0.0,), (command,))

    @classmethod
    def of(cls, value: VelocityCommand | CommandSchedule) -> CommandSchedule:
        """``value`` as a schedule (a command is held from ``t = 0``)."""
        if isinstance(value, CommandSchedule):
            return value
        if isinstance(value, VelocityCommand):
            return cls.constant(value)
        raise InvalidParameterError(
            "command", value, "must be a VelocityCommand or a CommandSchedule"
        )

    @classmethod
    def from_mapping(cls, data: Any, where: str = "command") -> CommandSchedule:
        """From a parsed TOML document: ``[[command]]`` tables of ``t``, ``vx``, ``vy``,
        ``yaw_rate`` (missing velocities 0).

        Raises:
            InvalidParameterError: A missing or unknown key or a bad value, named
                ``command[i].key``.
        """
        if not isinstance(data, dict):
            raise InvalidParameterError(where, data, "must hold [[command]] tables")
        for key in sorted(set(data) - {"command"}):
            raise InvalidParameterError(
                key, data[key], "unknown key: a command file holds only [[command]] tables"
            )
        rows = data.get("command")
        if not isinstance(rows, list) or not rows:
            raise InvalidParameterError(where, rows, "needs at least one [[command]] table")
        times: list[float] = []
        commands: list[VelocityCommand] = []
        for i, row in enumerate(rows):
            name = f"{where}[{i}]"
            if not isinstance(row, dict):
                raise InvalidParameterError(name, row, "must be a table")
            for key in row:
                if key not in ("t", "vx", "vy", "yaw_rate"):
                    raise InvalidParameterError(
                        f"{name}.{key}", row[key], "unknown key; known: t, vx, vy, yaw_rate"
                    )
            if "t" not in row:
                raise InvalidParameterError(f"{name}.t", None, "missing start time [s]")
            times.append(non_negative(f"{name}.t", row["t"]))
            values = {k: finite(f"{name}.{k}", row.get(k, 0.0)) for k in ("vx", "vy", "yaw_rate")}
            commands.append(VelocityCommand(**values))
            if i > 0 and times[-1] <= times[-2]:
                raise InvalidParameterError(
                    f"{name}.t", row["t"], f"must be after {where}[{i - 1}].t={times[-2]}"
                )
        return cls(tuple(times), tuple(commands))

    @classmethod
    def from_toml(cls, path: str | Path) -> CommandSchedule:
        """Read a command file::

            [[command]]
            t = 0.0      # [s]
            vx = 0.2     # [m/s]
            [[command]]
            t = 4.0
            yaw_rate = 0.3   # [rad/s]

        Raises:
            InvalidParameterError: The file is missing, not TOML, or a value is bad
                (named ``command``, or ``command[i].key``).
        """
        p = Path(path)
        try:
            data = tomllib.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise InvalidParameterError("command", str(p), "file not found") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidParameterError("command", str(p), f"cannot read: {exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise InvalidParameterError("command", str(p), f"not valid TOML: {exc}") from None
        return cls.from_mapping(data)

    def at(self, t: float) -> VelocityCommand:
        """The command in force at ``t`` [s]."""
        time = finite("t", t)
        current = VelocityCommand()
        for start, command in zip(self.times, self.commands, strict=True):
            if start <= time + 1e-12:
                current = command
            else:
                break
        return current

    @property
    def fastest_speed(self) -> float:
        """The largest planar speed of the commands [m/s]."""
        return max(c.speed for c in self.commands)

    def as_list(self) -> list[dict[str, float]]:
        """``[{"t", "vx", "vy", "yaw_rate"}, ...]`` (for summaries)."""
        return [{"t": t, **c.as_dict()} for t, c in zip(self.times, self.commands, strict=True)]


@dataclass(frozen=True)
class StepLimits:
    """How far one step may move the heading frame.

    Attributes:
        max_step_length: Largest forward or backward increment ``|dx|`` [m].
        max_lateral_step: Largest lateral increment ``|dy|`` [m].
        max_step_turn: Largest turn ``|dtheta|`` [rad].
        max_speed: Fastest planar speed ``|(vx, vy)|`` measured feasible for the
            gait (the spec's fastest ``walking.gait_by_speed`` row) [m/s]; None: no
            bound.
        clamp_speed: A faster command has its ``(vx, vy)`` scaled down to
            ``max_speed`` (its yaw rate kept); False: it is walked as asked, with a
            warning (a walk that overrides the gait timing the table was measured
            with).
    """

    max_step_length: float
    max_lateral_step: float
    max_step_turn: float
    max_speed: float | None = None
    clamp_speed: bool = True

    def __post_init__(self) -> None:
        for name in ("max_step_length", "max_lateral_step", "max_step_turn"):
            object.__setattr__(self, name, non_negative(name, getattr(self, name)))
        if self.max_speed is not None:
            object.__setattr__(self, "max_speed", positive("max_speed", self.max_speed))
        if not isinstance(self.clamp_speed, bool):
            raise InvalidParameterError("clamp_speed", self.clamp_speed, "must be a bool")


@dataclass(frozen=True)
class GaitTiming:
    """The timing of one gait: what a ``walking.gait_by_speed`` row sets.

    Attributes:
        single_support_duration: Single support [s].
        double_support_duration: Double support between two steps [s].
        startend_double_support_duration: First and last double support [s].
        swing_height: Apex of the swing foot [m].
    """

    single_support_duration: float
    double_support_duration: float
    startend_double_support_duration: float
    swing_height: float

    def __post_init__(self) -> None:
        for name in (
            "single_support_duration",
            "double_support_duration",
            "startend_double_support_duration",
        ):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "swing_height", non_negative("swing_height", self.swing_height))

    @property
    def step_period(self) -> float:
        """Single plus double support [s]."""
        return self.single_support_duration + self.double_support_duration


@dataclass(frozen=True)
class GaitTable:
    """Gait timing per commanded planar speed: a step takes the first row whose
    ``speed`` reaches its command's ``|(vx, vy)|``, the last row beyond them.

    Attributes:
        speeds: Each row's speed [m/s], increasing.
        timings: Each row's timing.
    """

    speeds: tuple[float, ...]
    timings: tuple[GaitTiming, ...]

    def __post_init__(self) -> None:
        speeds, timings = tuple(self.speeds), tuple(self.timings)
        if not speeds or len(speeds) != len(timings):
            raise InvalidParameterError(
                "speeds", speeds, f"needs one speed per timing ({len(timings)}), at least one"
            )
        checked = _increasing("speeds", speeds, "above")
        _all_of("timings", timings, GaitTiming)
        object.__setattr__(self, "speeds", checked)
        object.__setattr__(self, "timings", timings)

    def row_for(self, speed: float) -> int:
        """Index of the row serving planar speed ``speed`` [m/s]."""
        v = finite("speed", speed)
        for i, limit in enumerate(self.speeds):
            if v <= limit * (1.0 + 1e-12):
                return i
        return len(self.speeds) - 1

    def for_speed(self, speed: float) -> GaitTiming:
        """The timing of the row serving ``speed`` [m/s]."""
        return self.timings[self.row_for(speed)]


@dataclass(frozen=True)
class WalkTiming:
    """The duration of every support of a walk and the swing height of every step.

    Attributes:
        support_durations: The ``2 N + 1`` supports of ``N`` steps [s]: the first
            double support, then each step's single support and the double
            support after it (the last one the walk's final double support).
        swing_heights: Each step's swing apex [m], shape (N,).
        rows: Each step's row of the :class:`GaitTable`.
    """

    support_durations: tuple[float, ...]
    swing_heights: tuple[float, ...]
    rows: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        durations = tuple(
            positive(f"support_durations[{i}]", d) for i, d in enumerate(self.support_durations)
        )
        heights = tuple(
            non_negative(f"swing_heights[{i}]", h) for i, h in enumerate(self.swing_heights)
        )
        if len(durations) != 2 * len(heights) + 1 or not heights:
            raise InvalidParameterError(
                "support_durations",
                len(durations),
                f"needs 2 N + 1 supports for N = {len(heights)} steps (N > 0)",
            )
        if self.rows and len(self.rows) != len(heights):
            raise InvalidParameterError(
                "rows", self.rows, f"needs one row per step ({len(heights)})"
            )
        object.__setattr__(self, "support_durations", durations)
        object.__setattr__(self, "swing_heights", heights)
        object.__setattr__(self, "rows", tuple(int(r) for r in self.rows))

    @property
    def steps(self) -> int:
        """Number of steps."""
        return len(self.swing_heights)

    @property
    def duration(self) -> float:
        """Duration of the walk [s]."""
        return float(sum(self.support_durations))

    @property
    def single_support_durations(self) -> tuple[float, ...]:
        """Each step's single support [s]."""
        return self.support_durations[1::2]

    @property
    def lift_offs(self) -> tuple[float, ...]:
        """Each step's lift-off time [s] (the walk starting at 0)."""
        out, t = [], 0.0
        for k in range(self.steps):
            t += self.support_durations[2 * k]
            out.append(t)
            t += self.support_durations[2 * k + 1]
        return tuple(out)


@dataclass(frozen=True, eq=False)
class CommandFootsteps:
    """Footsteps of a commanded walk, with what the command asked for and got.

    Attributes:
        plan: The footsteps (the two initial soles first).
        increments: ``(dx, dy, dtheta)`` of each step's heading [m, m, rad], shape
            (steps, 3); the last step's is zero (it brings the feet together).
        headings: The heading frame before the first step and after each step
            (SE(2) matrices), shape (steps + 1, 3, 3).
        commands: The command in force at each step's lift-off.
        warnings: One line per command that the step limits clamped.
        swing_gaps: Each step's :func:`swing_clearance` [m], shape (steps,); empty
            when the soles were not given (``sole=None``).
        timing: Each support's duration and each step's swing height, from the
            :class:`GaitTable` given (None: every step the one ``step_period``).
    """

    plan: FootstepPlan
    increments: NDArray[np.float64]
    headings: NDArray[np.float64]
    commands: tuple[VelocityCommand, ...]
    warnings: tuple[str, ...]
    swing_gaps: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros(0))
    timing: WalkTiming | None = None


def _se2(x: float, y: float, theta: float) -> NDArray[np.float64]:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def _sole(H: NDArray[np.float64], lateral: float, z: float) -> NDArray[np.float64]:
    """Sole frame (4, 4) at lateral offset ``lateral`` in heading ``H`` (3, 3)."""
    p = H @ np.array([0.0, lateral, 1.0])
    T = np.eye(4)
    T[:2, :2] = H[:2, :2]
    T[:2, 3] = p[:2]
    T[2, 3] = z
    return T


def _yaw(T: NDArray[np.float64]) -> float:
    return math.atan2(T[1, 0], T[0, 0])


def heading_of(T_world_left: ArrayLike, T_world_right: ArrayLike) -> NDArray[np.float64]:
    """The heading frame (3, 3) of two soles: their midpoint and mean yaw."""
    T_left = finite_array("T_world_left", T_world_left, (4, 4))
    T_right = finite_array("T_world_right", T_world_right, (4, 4))
    yaw_left, yaw_right = _yaw(T_left), _yaw(T_right)
    yaw = yaw_right + 0.5 * math.remainder(yaw_left - yaw_right, 2.0 * math.pi)
    mid = 0.5 * (T_left[:2, 3] + T_right[:2, 3])
    return _se2(float(mid[0]), float(mid[1]), yaw)


def _clamp(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def footsteps_from_command(
    command: VelocityCommand | CommandSchedule,
    T_world_left: ArrayLike,
    T_world_right: ArrayLike,
    *,
    steps: int,
    step_period: float,
    first_lift_off: float,
    feet_spacing: float,
    limits: StepLimits,
    first_swing: Side | None = None,
    robot_name: str = "the robot",
    sole: tuple[float, float] | None = None,
    min_gap: float = SOLE_GAP,
    min_swing_gap: float = SWING_GAP,
    gaits: GaitTable | None = None,
) -> CommandFootsteps:
    """``steps`` footsteps following ``command`` (module docstring), clamped to ``limits``
    and, given the soles, to the swing clearance.

    Args:
        command: A command, or a schedule read at each step's lift-off.
        T_world_left: Initial left sole, shape (4, 4).
        T_world_right: Initial right sole, shape (4, 4).
        steps: Number of steps (> 0); the last brings the feet side by side.
        step_period: Single plus double support [s]: step ``k`` lifts off at
            ``first_lift_off + (k - 1) step_period``.
        first_lift_off: Lift-off time of the first step [s] (the first double
            support's duration).
        feet_spacing: Lateral distance between the sole centres [m].
        limits: Step limits.
        first_swing: Foot that swings first; None: the side the first step moves
            or turns to (left when it goes straight).
        robot_name: Name used in the warnings.
        sole: ``(length, width)`` of the sole rectangles [m]: a footstep whose sole
            would come closer than ``min_gap`` to the other one (the toe or heel of
            a turn) moves outward, along its own lateral axis, until it does not;
            a command whose swings pass closer than ``min_swing_gap`` to the stance
            sole has its steps scaled down until they do not. None: no check.
        min_gap: Smallest distance between the two soles of a double support [m].
        min_swing_gap: Smallest distance between the swing sole, on its way, and
            the stance sole [m] (:func:`swing_clearance`).
        gaits: Gait timing per speed: each step walks its command's row (module
            docstring; ``step_period`` and ``first_lift_off`` are then not used) and
            the result's ``timing`` says so; None: every step ``step_period``.

    Raises:
        InvalidParameterError: Bad ``steps``, ``step_period``, ``first_swing`` or
            ``min_swing_gap``.
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
        raise InvalidParameterError("steps", steps, "must be a positive integer")
    period = positive("step_period", step_period)
    t0 = non_negative("first_lift_off", first_lift_off)
    spacing = positive("feet_spacing", feet_spacing)
    swing_gap = finite("min_swing_gap", min_swing_gap)
    schedule = CommandSchedule.of(command)
    T_left = finite_array("T_world_left", T_world_left, (4, 4))
    T_right = finite_array("T_world_right", T_world_right, (4, 4))
    if gaits is not None and not isinstance(gaits, GaitTable):
        raise InvalidParameterError("gaits", gaits, "must be a GaitTable or None")
    timing = None
    if gaits is None:
        commands = tuple(schedule.at(t0 + k * period) for k in range(steps))
        periods = [period] * steps
        last_lift_off = t0 + (steps - 2) * period  # the last step that moves the heading
    else:
        commands, timing = _timed_commands(schedule, gaits, steps)
        periods = [
            d + e
            for d, e in zip(
                timing.support_durations[1::2], timing.support_durations[2::2], strict=True
            )
        ]
        lift_offs = timing.lift_offs
        t0 = lift_offs[0]
        last_lift_off = lift_offs[-2] if steps > 1 else t0 - periods[0]
    boxed = np.zeros((steps, 3))  # within the speed and the per-axis limits
    warnings: list[str] = []
    reported: set[VelocityCommand] = set()
    for k, c in enumerate(commands[: steps - 1]):
        period = periods[k]
        walked, speed_warning = _within_speed(c, limits, robot_name)
        asked = (walked.vx * period, walked.vy * period, walked.yaw_rate * period)
        got = (
            _clamp(asked[0], limits.max_step_length),
            _clamp(asked[1], limits.max_lateral_step),
            _clamp(asked[2], limits.max_step_turn),
        )
        boxed[k] = got
        if (speed_warning or got != asked) and c not in reported:
            reported.add(c)
            parts = [speed_warning] if speed_warning else []
            parts += _clamp_parts(walked, asked, got, period, limits, robot_name)
            clamped = walked != c or got != asked
            head = "command clamped: " if clamped else "command beyond the measured gaits: "
            warnings.append(head + "; ".join(parts))
    for start in schedule.times:
        if start > last_lift_off + 1e-9:
            warnings.append(
                f"the command from t={start:g} s comes after the last step that moves "
                f"(lift-off at t={max(last_lift_off, t0):g} s): not walked; more steps would"
            )
    if first_swing is None:
        dx, dy, dtheta = boxed[0] if steps > 1 else (0.0, 0.0, 0.0)
        first_swing = "right" if (dy < 0.0 or (dy == 0.0 and dtheta < 0.0)) else "left"
    if first_swing not in ("left", "right"):
        raise InvalidParameterError("first_swing", first_swing, "must be 'left' or 'right'")
    layout = _Layout(T_left, T_right, first_swing, spacing, sole, min_gap)
    scales: dict[VelocityCommand, float] = {}
    increments = boxed.copy()
    footsteps, headings = layout.place(increments)
    gaps = layout.swing_gaps(footsteps)
    before: dict[VelocityCommand, float] = {}  # each scaled command's worst gap as asked
    for _ in range(4 * steps):
        short = np.flatnonzero(gaps < swing_gap - 1e-9)
        if short.size == 0:
            break
        k = int(short[0])
        scaled = _scale_to_clear(k, commands, boxed, scales, layout, swing_gap)
        if scaled is None:
            warnings.append(
                f"step {k + 1} swings {robot_name}'s sole {1e3 * gaps[k]:.1f} mm from the "
                f"stance sole, less than the {1e3 * swing_gap:g} mm swing clearance, and "
                "slower steps do not help: walked as planned"
            )
            break
        for c in scaled:
            before.setdefault(c, float(min(gaps[i] for i in range(steps) if commands[i] == c)))
        increments = _scaled(commands, boxed, scales)
        footsteps, headings = layout.place(increments)
        gaps = layout.swing_gaps(footsteps)
    for c, worst in before.items():
        period = periods[commands.index(c)]
        warnings.append(
            _swing_warning(c, worst, scales[c], boxed, commands, period, swing_gap, robot_name)
        )
    plan = FootstepPlan(tuple(footsteps), float(increments[0, 0]))
    return CommandFootsteps(
        plan, increments, np.stack(headings), commands, tuple(warnings), gaps, timing
    )


def _timed_commands(
    schedule: CommandSchedule, gaits: GaitTable, steps: int
) -> tuple[tuple[VelocityCommand, ...], WalkTiming]:
    """Each step's command (in force at its lift-off) and the walk's timing: the
    first double support the row of the command at ``t = 0``, each step its
    command's row (its single support and the double support after it; the last
    step's the final double support)."""
    start = gaits.for_speed(schedule.at(0.0).speed)
    durations = [start.startend_double_support_duration]
    commands: list[VelocityCommand] = []
    heights: list[float] = []
    rows: list[int] = []
    t = durations[0]
    for k in range(steps):
        command = schedule.at(t)
        row = gaits.row_for(command.speed)
        gait = gaits.timings[row]
        last = k == steps - 1
        after = gait.startend_double_support_duration if last else gait.double_support_duration
        durations += [gait.single_support_duration, after]
        commands.append(command)
        heights.append(gait.swing_height)
        rows.append(row)
        t += gait.step_period
    return tuple(commands), WalkTiming(tuple(durations), tuple(heights), tuple(rows))


class _Layout:
    """Places the footsteps of given heading increments (module docstring) and
    measures their swings."""

    def __init__(
        self,
        T_left: NDArray[np.float64],
        T_right: NDArray[np.float64],
        first_swing: Side,
        spacing: float,
        sole: tuple[float, float] | None,
        min_gap: float,
    ) -> None:
        self.initial = (
            (Footstep("left", T_left), Footstep("right", T_right))
            if first_swing == "left"
            else (Footstep("right", T_right), Footstep("left", T_left))
        )
        self.H0 = heading_of(T_left, T_right)
        self.z = 0.5 * (T_left[2, 3] + T_right[2, 3])
        self.first_swing: Side = first_swing
        self.spacing, self.sole, self.min_gap = spacing, sole, min_gap

    def place(
        self, increments: NDArray[np.float64], upto: int | None = None
    ) -> tuple[list[Footstep], list[NDArray[np.float64]]]:
        """The footsteps (the two initial soles first) and the headings (of the
        first ``upto`` steps; None: all)."""
        steps = len(increments)
        footsteps = list(self.initial)
        H = self.H0
        side = self.first_swing
        headings = [H]
        for k in range(steps if upto is None else min(upto, steps)):
            dx, dy, dtheta = increments[k]
            sign = 1.0 if side == "left" else -1.0
            if k == steps - 1:  # beside the last footstep, at the feet spacing
                T_other = footsteps[-1].T_world_sole
                T = T_other.copy()
                T[:3, 3] = T_other[:3, 3] + T_other[:3, 1] * sign * self.spacing
            else:
                H = H @ _se2(dx, dy, dtheta)
                # a sole on the side the walk moves to opens by dy; the other closes
                T = _sole(H, sign * (0.5 * self.spacing + max(0.0, sign * dy)), self.z)
            if self.sole is not None:
                T = _apart(T, footsteps[-1].T_world_sole, sign, self.sole, self.min_gap)
            headings.append(H)
            footsteps.append(Footstep(side, T))
            side = "right" if side == "left" else "left"
        return footsteps, headings

    def swing_gaps(self, footsteps: Sequence[Footstep]) -> NDArray[np.float64]:
        """Each step's :func:`swing_clearance` (empty without the soles)."""
        if self.sole is None:
            return np.zeros(0)
        return np.array(
            [
                swing_clearance(
                    footsteps[j - 2].T_world_sole,
                    footsteps[j].T_world_sole,
                    footsteps[j - 1].T_world_sole,
                    self.sole,
                )
                for j in range(2, len(footsteps))
            ]
        )


def _scaled(
    commands: Sequence[VelocityCommand],
    boxed: NDArray[np.float64],
    scales: dict[VelocityCommand, float],
) -> NDArray[np.float64]:
    factors = np.array([scales.get(c, 1.0) for c in commands])
    return boxed * factors[:, None]


def _scale_to_clear(
    k: int,
    commands: Sequence[VelocityCommand],
    boxed: NDArray[np.float64],
    scales: dict[VelocityCommand, float],
    layout: _Layout,
    swing_gap: float,
) -> tuple[VelocityCommand, ...] | None:
    """Scale down (in ``scales``) the command of step ``k``, or failing that the
    commands of steps ``k`` and ``k - 1`` (a swing spans two increments), by the
    largest factor that gives steps ``0 .. k`` their swing clearance.

    Returns:
        The commands scaled, or None when even a zero factor does not help.
    """
    moving = [i for i in (k, k - 1) if 0 <= i < len(commands) - 1 and np.any(boxed[i])]
    for blamed in (tuple({commands[i] for i in moving[:1]}), tuple({commands[i] for i in moving})):
        if not blamed:
            continue

        def clears(factor: float, blamed: tuple[VelocityCommand, ...] = blamed) -> bool:
            trial = dict(scales)
            for c in blamed:
                trial[c] = scales.get(c, 1.0) * factor
            footsteps, _ = layout.place(_scaled(commands, boxed, trial), upto=k + 1)
            return bool(np.all(layout.swing_gaps(footsteps) >= swing_gap - 1e-9))

        if not clears(0.0):
            continue
        low, high = 0.0, 1.0
        for _ in range(_SCALE_BISECTIONS):
            mid = 0.5 * (low + high)
            low, high = (mid, high) if clears(mid) else (low, mid)
        for c in blamed:
            scales[c] = scales.get(c, 1.0) * low
        return blamed
    return None


def _swing_warning(
    command: VelocityCommand,
    worst: float,
    scale: float,
    boxed: NDArray[np.float64],
    commands: Sequence[VelocityCommand],
    period: float,
    swing_gap: float,
    robot_name: str,
) -> str:
    """The warning of a command whose steps were scaled for the swing clearance."""
    step = boxed[commands.index(command)]
    dx, dy, dtheta = step
    sx, sy, st = scale * step
    return (
        f"command clamped: vx={command.vx:g} m/s, vy={command.vy:g} m/s, "
        f"yaw_rate={command.yaw_rate:g} rad/s asks for steps of ({dx:.3f} m, {dy:.3f} m, "
        f"{dtheta:.3f} rad) whose swing passes {1e3 * worst:.1f} mm from {robot_name}'s "
        f"stance sole, less than the {1e3 * swing_gap:g} mm swing clearance (the swing "
        f"foot would hit the stance foot): steps scaled by {scale:.3f} to ({sx:.3f} m, "
        f"{sy:.3f} m, {st:.3f} rad), i.e. vx={sx / period:.3f} m/s, vy={sy / period:.3f} "
        f"m/s, yaw_rate={st / period:.3f} rad/s (the same turning radius)"
    )


def swing_clearance(
    T_from: ArrayLike,
    T_to: ArrayLike,
    T_stance: ArrayLike,
    sole: tuple[float, float],
    samples: int = SWING_SAMPLES,
) -> float:
    """Smallest distance [m] between a swing sole and the stance sole, as far as
    separating axes tell it (:func:`sole_gap`; < 0: they overlap).

    The swing is PlaCo's: the sole centre on the straight line from ``T_from`` to
    ``T_to``, its yaw turning in proportion to the distance covered (both follow one
    cubic in time, so the path does not depend on the timing), measured at
    ``samples`` points evenly spread along it. The swing's height is ignored: the
    feet pass each other low, at lift-off and touchdown.

    Args:
        T_from: Swing sole before the step, shape (4, 4).
        T_to: Swing sole after it, shape (4, 4).
        T_stance: Stance sole, shape (4, 4).
        sole: ``(length, width)`` of both soles [m].
        samples: Points along the swing (>= 2).
    """
    A = finite_array("T_from", T_from, (4, 4))
    B = finite_array("T_to", T_to, (4, 4))
    S = finite_array("T_stance", T_stance, (4, 4))
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise InvalidParameterError("samples", samples, "must be an integer >= 2")
    s = np.linspace(0.0, 1.0, samples)
    yaw = _yaw(A) + s * math.remainder(_yaw(B) - _yaw(A), 2.0 * math.pi)
    cos, sin = np.cos(yaw), np.sin(yaw)
    R = np.stack([np.stack([cos, -sin], -1), np.stack([sin, cos], -1)], -2)  # (n, 2, 2)
    p = A[:2, 3] + s[:, None] * (B[:2, 3] - A[:2, 3])  # (n, 2)
    local = _sole_corners(sole)  # (4, 2)
    swing = np.einsum("nij,kj->nki", R, local) + p[:, None, :]  # (n, 4, 2)
    stance = local @ S[:2, :2].T + S[:2, 3]  # (4, 2)
    # axes of the swing sole (n, 2, 2) and of the stance sole (2, 2), as rows
    axes = np.concatenate([np.swapaxes(R, 1, 2), np.broadcast_to(S[:2, :2].T, R.shape)], 1)
    pa = np.einsum("nki,nmi->nmk", swing, axes)  # (n, 4 axes, 4 corners)
    pb = np.einsum("ki,nmi->nmk", stance, axes)
    gap = np.maximum(pb.min(-1) - pa.max(-1), pa.min(-1) - pb.max(-1)).max(-1)  # (n,)
    return float(gap.min())


def _sole_corners(sole: tuple[float, float]) -> NDArray[np.float64]:
    length, width = sole
    return 0.5 * np.array([[length, width], [-length, width], [-length, -width], [length, -width]])


def sole_gap(
    T_a: NDArray[np.float64], T_b: NDArray[np.float64], sole: tuple[float, float]
) -> float:
    """Distance between two sole rectangles ``(length, width)`` at ``T_a``, ``T_b`` as far
    as separating axes tell it (the largest gap along an edge normal; < 0: they overlap)."""
    length, width = sole
    local = 0.5 * np.array([[length, width], [-length, width], [-length, -width], [length, -width]])
    a = local @ T_a[:2, :2].T + T_a[:2, 3]
    b = local @ T_b[:2, :2].T + T_b[:2, 3]
    best = -math.inf
    for T in (T_a, T_b):
        for axis in (T[:2, 0], T[:2, 1]):
            pa, pb = a @ axis, b @ axis
            best = max(best, pb.min() - pa.max(), pa.min() - pb.max())
    return float(best)


def _apart(
    T: NDArray[np.float64],
    T_other: NDArray[np.float64],
    sign: float,
    sole: tuple[float, float],
    min_gap: float,
) -> NDArray[np.float64]:
    """``T`` moved outward (``sign``: +1 left) in steps of 5 mm until its sole keeps
    ``min_gap`` from the other one (at most 10 cm)."""
    out = T.copy()
    for _ in range(20):
        if sole_gap(out, T_other, sole) >= min_gap - 1e-9:
            break
        out[:3, 3] += out[:3, 1] * sign * 0.005
    return out


def _within_speed(
    command: VelocityCommand, limits: StepLimits, robot_name: str
) -> tuple[VelocityCommand, str]:
    """``command`` with its ``(vx, vy)`` scaled down to ``limits.max_speed`` (when it
    is faster and ``limits.clamp_speed``), and the warning ("" within the limit)."""
    limit, speed = limits.max_speed, command.speed
    if limit is None or speed <= limit * (1.0 + 1e-12):
        return command, ""
    beyond = (
        f"|v|={speed:.3g} m/s is beyond {robot_name}'s fastest gait measured feasible, "
        f"{limit:g} m/s (walking.gait_by_speed)"
    )
    if not limits.clamp_speed:
        return command, (
            f"{beyond}, measured with the spec's gait timing, which this walk overrides: "
            "not clamped to it"
        )
    scale = limit / speed
    walked = VelocityCommand(command.vx * scale, command.vy * scale, command.yaw_rate)
    return walked, f"{beyond}: clamped to {limit:g} m/s"


def _clamp_parts(
    command: VelocityCommand,
    asked: tuple[float, float, float],
    got: tuple[float, float, float],
    period: float,
    limits: StepLimits,
    robot_name: str,
) -> list[str]:
    """One phrase per increment that a step limit clamped."""
    parts = []
    names = (
        ("vx", "m/s", "step length", limits.max_step_length, "m", "walking.max_step_length"),
        ("vy", "m/s", "lateral step", limits.max_lateral_step, "m", "walking.max_lateral_step"),
        (
            "yaw_rate",
            "rad/s",
            "turn per step",
            limits.max_step_turn,
            "rad",
            "walking.max_step_turn",
        ),
    )
    for i, (name, unit, what, limit, lunit, field) in enumerate(names):
        if got[i] != asked[i]:
            parts.append(
                f"{name}={getattr(command, name):g} {unit} asks for a {what} of "
                f"{abs(asked[i]):.3f} {lunit} per {period:g} s step, beyond {robot_name}'s "
                f"limit of {limit:g} {lunit} ({field}): clamped to {got[i] / period:.3f} {unit}"
            )
    return parts
