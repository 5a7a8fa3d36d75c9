"""Footstep plans made by PlaCo's footstep planners."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite, finite_array
from udewalk.errors import InvalidParameterError, PlanningError
from udewalk.planning.gait import GaitParameters

if TYPE_CHECKING:
    import placo

Side = Literal["left", "right"]
#: Footstep planners of PlaCo this module drives.
FOOTSTEP_PLANNERS: tuple[str, ...] = ("repetitive", "naive")


@dataclass(frozen=True, eq=False)
class Footstep:
    """Where one sole is placed.

    Attributes:
        side: ``"left"`` or ``"right"``.
        T_world_sole: Sole frame on the ground (x forward, z up) [m], shape (4, 4).
    """

    side: Side
    T_world_sole: NDArray[np.float64]

    def __post_init__(self) -> None:
        if self.side not in ("left", "right"):
            raise InvalidParameterError("side", self.side, "must be 'left' or 'right'")
        T = finite_array("T_world_sole", self.T_world_sole, (4, 4))
        T.setflags(write=False)
        object.__setattr__(self, "T_world_sole", T)

    @property
    def p_world_sole(self) -> NDArray[np.float64]:
        """Sole centre [m], shape (3,)."""
        return np.asarray(self.T_world_sole[:3, 3])


@dataclass(frozen=True)
class FootstepPlan:
    """An ordered sequence of footsteps, the two initial soles first.

    Attributes:
        footsteps: The two initial soles (flying foot first), then one footstep
            per step; the last step brings the feet side by side.
        step_length: Forward offset between successive footsteps [m].
    """

    footsteps: tuple[Footstep, ...]
    step_length: float

    def __post_init__(self) -> None:
        if len(self.footsteps) < 2:  # two: standing, a plan of zero steps
            raise InvalidParameterError(
                "footsteps", len(self.footsteps), "needs at least the two initial soles"
            )
        object.__setattr__(self, "step_length", finite("step_length", self.step_length))

    @property
    def steps(self) -> int:
        """Number of steps (swing phases)."""
        return len(self.footsteps) - 2

    @property
    def T_world_soles(self) -> NDArray[np.float64]:
        """Every footstep's sole frame [m], shape (N, 4, 4)."""
        return np.stack([f.T_world_sole for f in self.footsteps])

    @property
    def distance(self) -> float:
        """Displacement [m] of the mid-point of the feet, from start to end."""
        start = 0.5 * (self.footsteps[0].p_world_sole + self.footsteps[1].p_world_sole)
        end = 0.5 * (self.footsteps[-1].p_world_sole + self.footsteps[-2].p_world_sole)
        return float(np.linalg.norm((end - start)[:2]))


def _side_of(placo_side: object) -> Side:
    name = str(placo_side)
    if name not in ("left", "right"):
        raise PlanningError(f"PlaCo returned an unknown foot side {placo_side!r}")
    return "left" if name == "left" else "right"


def to_footsteps(placo_footsteps: object) -> tuple[Footstep, ...]:
    """Convert PlaCo footsteps (a ``placo.Footsteps`` vector) to :class:`Footstep`."""
    return tuple(
        Footstep(_side_of(f.side), np.array(f.frame))
        for f in placo_footsteps  # type: ignore[attr-defined]
    )


def plan_footsteps(
    gait: GaitParameters,
    placo_parameters: placo.HumanoidParameters,
    T_world_left: ArrayLike,
    T_world_right: ArrayLike,
    *,
    steps: int,
    step_length: float,
    first_swing: Side = "left",
    planner: str = "repetitive",
) -> tuple[FootstepPlan, object]:
    """Plan ``steps`` forward steps of ``step_length`` with a PlaCo footstep planner.

    ``"repetitive"`` repeats the same step ``steps - 1`` times and closes with a
    step that brings the feet side by side. ``"naive"`` walks towards the goal
    the repetitive plan would reach, with steps PlaCo chooses (clipped to
    ``gait.max_step_length``).

    Args:
        gait: Gait parameters (step limits).
        placo_parameters: The same gait as PlaCo parameters (kept alive by the caller).
        T_world_left: Initial left sole frame, shape (4, 4).
        T_world_right: Initial right sole frame, shape (4, 4).
        steps: Number of steps (> 0).
        step_length: Forward offset between successive footsteps [m], at most
            ``gait.max_step_length``.
        first_swing: Foot that swings first.
        planner: ``"repetitive"`` or ``"naive"``.

    Returns:
        The plan and the PlaCo footsteps it was made from (for the generator).
    """
    import placo

    if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
        raise InvalidParameterError("steps", steps, "must be a positive integer")
    length = finite("step_length", step_length)
    if length < 0.0:
        raise InvalidParameterError("step_length", step_length, "must be >= 0 (forward walk)")
    if length > gait.max_step_length + 1e-12:
        raise InvalidParameterError(
            "step_length",
            step_length,
            f"exceeds the robot's step-length limit of {gait.max_step_length} m",
        )
    if first_swing not in ("left", "right"):
        raise InvalidParameterError("first_swing", first_swing, "must be 'left' or 'right'")
    if planner not in FOOTSTEP_PLANNERS:
        raise InvalidParameterError("planner", planner, f"must be one of {list(FOOTSTEP_PLANNERS)}")
    T_left = placo.flatten_on_floor(finite_array("T_world_left", T_world_left, (4, 4)))
    T_right = placo.flatten_on_floor(finite_array("T_world_right", T_world_right, (4, 4)))
    side = (
        placo.HumanoidRobot_Side.left if first_swing == "left" else placo.HumanoidRobot_Side.right
    )

    repetitive = placo.FootstepsPlannerRepetitive(placo_parameters)
    repetitive.configure(length, 0.0, 0.0, steps)
    placo_steps = repetitive.plan(side, T_left, T_right)
    if planner == "naive":
        goal = to_footsteps(placo_steps)
        goal_left = next(f for f in reversed(goal) if f.side == "left")
        goal_right = next(f for f in reversed(goal) if f.side == "right")
        placo_parameters.walk_max_dx_forward = max(length, 1e-3)
        naive = placo.FootstepsPlannerNaive(placo_parameters)
        naive.configure(goal_left.T_world_sole, goal_right.T_world_sole)
        placo_steps = naive.plan(side, T_left, T_right)
    footsteps = to_footsteps(placo_steps)
    _check_steps(footsteps, gait, length if planner == "repetitive" else None)
    return FootstepPlan(footsteps, length), placo_steps


def _check_steps(
    footsteps: tuple[Footstep, ...], gait: GaitParameters, step_length: float | None
) -> None:
    """Raise :class:`PlanningError` if a planned step is not what was asked for.

    PlaCo shrinks a step (by 0.9, up to 32 times) while the two soles, grown by
    1 cm, overlap; soles closer than that laterally make every step tiny.
    """
    for i in range(2, len(footsteps)):
        prev, new = footsteps[i - 1], footsteps[i]
        if prev.side == new.side:
            raise PlanningError(f"footstep {i} is on the same side as footstep {i - 1}")
        T_prev_new = np.linalg.solve(prev.T_world_sole, new.T_world_sole)
        dx = T_prev_new[0, 3]
        if abs(dx) > gait.max_step_length * (1.0 + 1e-6):
            raise PlanningError(
                f"footstep {i} is {dx:.3f} m ahead of the previous one, beyond the "
                f"step-length limit {gait.max_step_length} m"
            )
        expected = 0.0 if i == len(footsteps) - 1 else step_length
        if expected is not None and abs(dx - expected) > 1e-6:
            raise PlanningError(
                f"PlaCo's footstep planner made step {i - 1} {dx:.4f} m long instead of "
                f"{expected:.4f} m (it shrinks steps whose soles, grown by 1 cm, overlap: "
                f"feet_spacing={gait.feet_spacing} m, foot_width={gait.foot_width} m)"
            )
