"""``push --find-max`` as a force grid: every force tried, in parallel processes.

:func:`find_max_push_grid` replaces the bisection of
:func:`udewalk.experiments.push.find_max_push`: the force is not assumed
monotonic (:mod:`udewalk.metrics.push_search`). By default the grid runs every
10 N from 0 to 1.5 times the exact capture-point bound of the push
(:mod:`udewalk.metrics.capture_bounds`: double support standing, the stance sole
walking), and reports that bound beside the impulsive one.

Each trial is :func:`push_trial`, a plain function of a frozen
:class:`~udewalk.experiments.push.PushSetup` and the force, picklable, so a
process pool (or a Dask cluster) can run it; the robot is loaded once per
worker process.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

from udewalk._validation import positive
from udewalk.metrics.capture_bounds import PushBounds, standing_push_bounds, walking_push_bounds
from udewalk.metrics.push_search import PushSearchResult, PushTrial, force_grid, grid_search

#: Grid step [N] and upper end (times the exact bound) by default.
DEFAULT_FORCE_STEP = 10.0
DEFAULT_UPPER_RATIO = 1.5

_ROBOTS: dict[str, Any] = {}


def _robot(name: str) -> Any:
    """The robot ``name``, loaded once per process."""
    if name not in _ROBOTS:
        from udewalk.robots import load_robot

        _ROBOTS[name] = load_robot(name)
    return _ROBOTS[name]


def push_trial(setup: Any, force: float) -> dict[str, Any]:
    """Run ``setup`` (a :class:`~udewalk.experiments.push.PushSetup`) at ``force`` [N].

    Returns the run's JSON-ready summary (``"outcome"`` among its keys).
    """
    from udewalk.experiments.push import run_push

    result = run_push(replace(setup, force=float(force)), robot=_robot(setup.robot))
    summary: dict[str, Any] = dict(result.to_dict())
    summary.pop("setup", None)  # the search states the setup once
    summary["outcome"] = result.outcome
    return summary


def push_bounds_of(setup: Any) -> PushBounds:
    """Exact and impulsive bounds of ``setup``'s push (its direction, duration, body).

    Standing: double support at the robot's initial posture, pushed at the height
    of ``setup.body``. Walking: the support of the planned walk at the push
    start, pushed at the CoM height (the trunk's height in a walk is not planned).
    """
    robot = _robot(setup.robot)
    if setup.phase == "standing":
        return standing_push_bounds(robot, setup.direction_deg, setup.duration, setup.body)
    from udewalk.experiments.push import _walking_start
    from udewalk.experiments.walk import WalkConfig, prepare_walk

    start = setup.start if setup.start is not None else round(_walking_start(robot), 3)
    prepared = prepare_walk(WalkConfig(robot=setup.robot, steps=setup.steps, plant="mujoco"))
    # The restructured PreparedWalk holds its reference; the older one, in its setup.
    holder = prepared if hasattr(prepared, "reference") else getattr(prepared, "setup")  # noqa: B009
    reference = holder.reference
    feet = dict(zip(("left", "right"), robot.spec.foot.rectangles, strict=True))
    return walking_push_bounds(
        reference, robot.mass, start, setup.direction_deg, setup.duration, rectangles=feet
    )


@dataclass(frozen=True)
class PushGridResult:
    """A grid search of one push setup and the bounds it is compared with.

    Attributes:
        setup: The setup (its ``force`` is the one varied).
        bounds: Exact and impulsive capture-point bounds.
        search: The grid's trials and summary.
    """

    setup: Any
    bounds: PushBounds
    search: PushSearchResult

    @property
    def ratio_to_exact_bound(self) -> float | None:
        """``max_recovered_all_below / bounds.exact`` (None without a recovered force)."""
        best = self.search.max_recovered_all_below
        return None if best is None or self.bounds.exact <= 0 else best / self.bounds.exact

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields (the setup without its force)."""
        setup = asdict(self.setup)
        setup.pop("force", None)
        return {
            "setup": setup,
            "capture_point_bounds": {
                **asdict(self.bounds),
                "impulse": self.bounds.impulse,
            },
            "ratio_to_exact_bound": self.ratio_to_exact_bound,
            **self.search.as_dict(),
        }


def find_max_push_grid(
    setup: Any,
    forces: Sequence[float] | None = None,
    *,
    step: float = DEFAULT_FORCE_STEP,
    upper: float | None = None,
    jobs: int | None = None,
    on_trial: Callable[[PushTrial], None] | None = None,
) -> PushGridResult:
    """Run ``setup`` at every force of a grid (module docstring).

    Args:
        setup: The :class:`~udewalk.experiments.push.PushSetup` (its force is ignored).
        forces: Forces to try [N]; None: every ``step`` from 0 to ``upper``.
        step: Grid step [N].
        upper: Largest force [N]; None: 1.5 times the exact bound.
        jobs: Worker processes; None: the cores available.
        on_trial: Called with each finished trial (in this process).
    """
    bounds = push_bounds_of(setup)
    if forces is None:
        top = DEFAULT_UPPER_RATIO * bounds.exact if upper is None else positive("upper", upper)
        forces = force_grid(top, step)
    search = grid_search(functools.partial(push_trial, setup), forces, jobs, on_trial=on_trial)
    return PushGridResult(setup, bounds, search)
